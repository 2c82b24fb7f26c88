# bench: see README
