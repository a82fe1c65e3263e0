"""The tracer on the GPU: shader assembly, programs and GL objects, the scene's upload, screen tiles
and the renderer.  The planning modules (shader_source, tiles, pruning, bvh, sky_upload) are GL-free."""
