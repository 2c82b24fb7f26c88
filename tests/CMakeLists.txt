# tests: see README
