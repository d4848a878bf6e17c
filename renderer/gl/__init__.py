"""The only package that touches OpenGL: context creation, GPU mesh cache, cel pipeline and
the render worker. Importing ``renderer.gl.worker`` (or ``errors``, ``result``) does not import
moderngl: the server needs the worker and its error types without GL; only the render process
(``renderer.gl.child``) imports the pipeline."""
