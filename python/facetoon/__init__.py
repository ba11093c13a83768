"""facetoon: one face photo -> a cartoon frame or a looping animation.

A thin binding (cffi, ABI mode) over the shared library libfacetoon; images
are numpy arrays of shape (H, W, 3) and dtype uint8 (RGB), in and out.

    import numpy as np, facetoon
    rgb = facetoon.load_image("face.jpg")             # or np.asarray(PIL image)
    pts = facetoon.landmarks(rgb)                       # (68, 2) float64
    toon = facetoon.render(rgb, expr={"happiness": 0.8})
    facetoon.animate(rgb, "out.gif", expr={"surprise": 1.0}, duration=2, fps=25)

Every failure raises: TypeError / ValueError for bad arguments (checked here,
before the library is called), and facetoon.Error subclasses for what the
library reports (the status name and the library's detail are the message):
NoFaceError (also a ValueError), ArgumentError (ValueError), FileError
(OSError), OutOfMemoryError (MemoryError), CancelledError.

The library is found through FACETOON_LIBRARY, the build tree of a source
checkout, pkg-config, then the system loader (see facetoon._ffi).
"""
from ._core import (EXPRESSIONS, ArgumentError, CancelledError, Error, Face,
                    FileError, NoFaceError, OutOfMemoryError, animate, landmarks,
                    library_path, load_image, render, save_image, styles, version)

__version__ = "0.2.0"
__all__ = [
    "EXPRESSIONS", "ArgumentError", "CancelledError", "Error", "Face", "FileError",
    "NoFaceError", "OutOfMemoryError", "animate", "landmarks", "library_path",
    "load_image", "render", "save_image", "styles", "version",
]
