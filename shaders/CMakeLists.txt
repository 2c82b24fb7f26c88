# shaders: see README
