# backend_opengl: see README
