"""The only package that touches OpenGL: context creation, GPU mesh cache, cel pipeline and
the render worker. Importing ``renderer.gl.worker`` does not import moderngl (the server needs
its error types without GL); the worker thread imports the pipeline when it starts."""
