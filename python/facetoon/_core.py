"""facetoon's Python API over libfacetoon (see the package docstring)."""
import math
import os
import threading

import numpy as np

from ._ffi import STATUS_NAMES, ffi, load

EXPRESSIONS = ("happiness", "sadness", "fear", "anger", "disgust", "surprise")
_FORMATS = ("gif", "mp4", "webm", "webp", "png")   # names ft_anim_format_from_name knows
_MAX_DIM = 65535                                  # FT_MAX_DIM
_MAX_FACE = 100000                                # the CLI's --face N: 0..100000
_MAX_SIZE = 8192                                  # the CLI's --size N: 16..8192

# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------


class Error(Exception):
    """A failure reported by libfacetoon.

    ``status`` is the status name (``"FT_ERR_NO_FACE"``, ...), ``code`` its
    number and ``detail`` the library's one-line detail ("" when it gave
    none). Subclasses also derive from the matching built-in exception.
    """

    def __init__(self, message, status="FT_ERR_INTERNAL", code=None, detail=""):
        super().__init__(message)
        self.status = status
        self.code = code
        self.detail = detail


class NoFaceError(Error, ValueError):
    """No face in the image (FT_ERR_NO_FACE)."""


class ArgumentError(Error, ValueError):
    """The library refused an argument (FT_ERR_INVALID_ARG, FT_ERR_RANGE,
    FT_ERR_TOO_LARGE)."""


class FileError(Error, OSError):
    """A file could not be read or written, or holds bad data (FT_ERR_IO,
    FT_ERR_EMPTY, FT_ERR_FORMAT, FT_ERR_TRUNCATED, FT_ERR_CORRUPT,
    FT_ERR_VERSION, FT_ERR_ENCODE, FT_ERR_UNSUPPORTED)."""


class OutOfMemoryError(Error, MemoryError):
    """FT_ERR_NOMEM."""


class CancelledError(Error):
    """FT_ERR_CANCELLED: a progress callback asked to stop."""


_CLASSES = {
    "FT_ERR_NO_FACE": NoFaceError,
    "FT_ERR_INVALID_ARG": ArgumentError,
    "FT_ERR_RANGE": ArgumentError,
    "FT_ERR_TOO_LARGE": ArgumentError,
    "FT_ERR_IO": FileError,
    "FT_ERR_EMPTY": FileError,
    "FT_ERR_FORMAT": FileError,
    "FT_ERR_TRUNCATED": FileError,
    "FT_ERR_CORRUPT": FileError,
    "FT_ERR_VERSION": FileError,
    "FT_ERR_ENCODE": FileError,
    "FT_ERR_UNSUPPORTED": FileError,
    "FT_ERR_NOMEM": OutOfMemoryError,
    "FT_ERR_CANCELLED": CancelledError,
}


def _error(code, detail="", what=None):
    """The exception for status `code`: "what: detail [FT_ERR_X: message]"."""
    lib = _lib()
    name = STATUS_NAMES[code] if 0 <= code < len(STATUS_NAMES) else "FT_ERR_%d" % code
    msg = ffi.string(lib.ft_strerror(code)).decode("utf-8", "replace")
    if isinstance(detail, bytes):
        detail = detail.decode("utf-8", "replace")
    text = detail if detail else msg
    if what:
        text = "%s: %s" % (what, text)
    text = "%s [%s%s]" % (text, name, ": " + msg if detail and detail != msg else "")
    cls = _CLASSES.get(name, Error)
    return cls(text, status=name, code=code, detail=detail)


def _c_detail(buf):
    return ffi.string(buf).decode("utf-8", "replace")


def _file_error(code, func, cpath):
    """_error for a call on the file cpath, with the library's detail
    ("cannot open x.png: No such file or directory"); the path is named
    once."""
    detail = _c_detail(_lib().ft_last_error())
    path = os.fsdecode(cpath)
    return _error(code, detail, func if path in detail else "%s: %s" % (func, path))


# --------------------------------------------------------------------------
# The library, the shared detector and shape model
# --------------------------------------------------------------------------

_state = {"lib": None, "path": None, "detector": None, "model": None}
_lock = threading.RLock()


def _lib():
    lib = _state["lib"]
    if lib is None:
        with _lock:
            if _state["lib"] is None:
                _state["lib"], _state["path"] = load()
            lib = _state["lib"]
    return lib


def _fn(name):
    """A library function, or a clear error when this libfacetoon lacks it."""
    lib = _lib()
    try:
        return getattr(lib, name)
    except AttributeError:
        raise Error("facetoon: %s has no %s (a libfacetoon older than this package; "
                    "rebuild it or point FACETOON_LIBRARY at a newer one)"
                    % (_state["path"], name), status="FT_ERR_UNSUPPORTED") from None


def library_path():
    """Path (or loader name) of the libfacetoon in use."""
    _lib()
    return _state["path"]


def version():
    """The library's version string, "MAJOR.MINOR.PATCH"."""
    return ffi.string(_lib().ft_version()).decode()


def _detector():
    """The default face detector, loaded once per process and shared (the
    library only reads it)."""
    if _state["detector"] is None:
        lib = _lib()
        with _lock:
            if _state["detector"] is None:
                out = ffi.new("ft_detector **")
                st = lib.ft_detector_load(ffi.NULL, out)
                if st != 0:
                    raise _error(st, _c_detail(lib.ft_last_error()), "facetoon: detector")
                _state["detector"] = ffi.gc(out[0], lib.ft_detector_destroy)
    return _state["detector"]


def _model():
    """The shipped shape model, loaded once per process and shared."""
    if _state["model"] is None:
        lib = _lib()
        with _lock:
            if _state["model"] is None:
                out = ffi.new("ft_shape_model **")
                st = lib.ft_shape_model_load(ffi.NULL, out)
                if st != 0:
                    raise _error(st, _c_detail(lib.ft_last_error()), "facetoon: shape model")
                _state["model"] = ffi.gc(out[0], lib.ft_shape_model_destroy)
    return _state["model"]


# --------------------------------------------------------------------------
# Arguments
# --------------------------------------------------------------------------


def _image(rgb, name="rgb"):
    """An ft_image viewing rgb's pixels (no copy). Returns (struct, keepalive)."""
    if not isinstance(rgb, np.ndarray):
        raise TypeError("%s must be a numpy.ndarray of dtype uint8 and shape (H, W, 3), "
                        "not %s" % (name, type(rgb).__name__))
    if rgb.dtype != np.uint8:
        raise TypeError("%s must have dtype uint8, not %s" % (name, rgb.dtype))
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError("%s must have shape (H, W, 3) (RGB), not %s"
                         % (name, tuple(rgb.shape)))
    h, w = int(rgb.shape[0]), int(rgb.shape[1])
    if not (1 <= w <= _MAX_DIM and 1 <= h <= _MAX_DIM):
        raise ValueError("%s is %dx%d: width and height must be in 1..%d"
                         % (name, w, h, _MAX_DIM))
    s0, s1, s2 = rgb.strides
    if s2 != 1 or s1 != 3 or s0 < 3 * w:
        raise ValueError("%s must be C-contiguous (rows of packed RGB pixels, strides "
                         "(>= 3W, 3, 1)), not strides %s: pass np.ascontiguousarray(%s)"
                         % (name, tuple(rgb.strides), name))
    img = ffi.new("ft_image *")
    img.width, img.height, img.channels = w, h, 3
    img.stride = s0
    img.data = ffi.cast("uint8_t *", rgb.__array_interface__["data"][0])
    img.owns = 0
    return img, rgb


def _to_array(cimg):
    """Copy an ft_image (RGB) into a new (H, W, 3) uint8 array."""
    h, w, c, stride = cimg.height, cimg.width, cimg.channels, cimg.stride
    buf = np.frombuffer(ffi.buffer(cimg.data, (h - 1) * stride + w * c), dtype=np.uint8)
    return np.lib.stride_tricks.as_strided(buf, shape=(h, w, c),
                                           strides=(stride, c, 1)).copy()


_NUMBERS = (int, float, np.integer, np.floating)


def _number(name, v, lo, hi):
    if isinstance(v, bool) or not isinstance(v, _NUMBERS):
        raise TypeError("%s must be a number, not %s" % (name, type(v).__name__))
    try:
        f = float(v)
    except OverflowError:           # an int beyond the float range: out of range too
        raise ValueError("%s must be a number in %g..%g, not an integer of %d digits"
                         % (name, lo, hi, len(str(abs(v))))) from None
    if not (math.isfinite(f) and lo <= f <= hi):
        raise ValueError("%s must be a number in %g..%g, not %r" % (name, lo, hi, v))
    return f


def _integer(name, v, lo, hi):
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError("%s must be an integer, not %s" % (name, type(v).__name__))
    v = int(v)
    if not lo <= v <= hi:
        raise ValueError("%s must be an integer in %d..%d, not %d" % (name, lo, hi, v))
    return v


def _mix(expr):
    """An ft_expr_mix from {"happiness": 0.8, ...} (None = neutral)."""
    lib = _lib()
    mix = ffi.new("ft_expr_mix *")
    if expr is None:
        return mix
    if not hasattr(expr, "items"):
        raise TypeError('expr must be a dict such as {"happiness": 0.8}, not %s'
                        % type(expr).__name__)
    seen = {}
    for key, w in expr.items():
        if not isinstance(key, str):
            raise TypeError("expr keys must be expression names, not %r" % (key,))
        # a NUL would end the C string early ("happy\0x" read as "happy")
        i = lib.ft_expr_from_name(key.encode()) if key.isascii() and "\0" not in key else -1
        if i < 0:
            raise ValueError("expr: unknown expression %r (known: %s)"
                             % (key, ", ".join(EXPRESSIONS)))
        if i in seen:  # an alias and its name: one weight would be dropped
            raise ValueError("expr: %r and %r name the same expression (%s)"
                             % (seen[i], key, EXPRESSIONS[i]))
        seen[i] = key
        mix.w[i] = _number("expr[%r]" % key, w, 0.0, 2.0)
    return mix


def _params(expr, eyes, mouth, brows):
    lib = _lib()
    p = ffi.new("ft_rig_params *")
    lib.ft_expr_to_params(_mix(expr), p)
    lib.ft_rig_params_apply_controls(p, _number("eyes", eyes, 0.0, 2.0),
                                     _number("mouth", mouth, -0.5, 0.8),
                                     _number("brows", brows, -1.0, 1.0))
    return p


def _style(style):
    if not isinstance(style, str):
        raise TypeError("style must be a string, not %s" % type(style).__name__)
    known = styles()
    if style not in known:
        raise ValueError("style must be one of %s, not %r" % (", ".join(known), style))
    return style.encode()


def styles():
    """The style names: "photo" (no cartoon pass) and the toon presets."""
    lib = _lib()
    names = ["photo"]
    i = 0
    while True:
        s = lib.ft_toon_preset_name(i)
        if s == ffi.NULL:
            break
        names.append(ffi.string(s).decode())
        i += 1
    return tuple(names)


def _points(a, name="landmarks"):
    """An ft_landmarks from a (68, 2) array-like of finite numbers."""
    try:
        arr = np.asarray(a)
    except (TypeError, ValueError):     # ragged nesting
        raise TypeError("%s must be a (68, 2) array of numbers" % name) from None
    # ints and floats only: numpy would also turn strings ("12.5"), bools
    # and complex numbers (dropping the imaginary part) into float64
    if arr.dtype.kind not in "iuf":
        raise TypeError("%s must be a (68, 2) array of numbers, not dtype %s"
                        % (name, arr.dtype))
    arr = arr.astype(np.float64)
    if arr.shape != (68, 2):
        raise ValueError("%s must have shape (68, 2), not %s" % (name, arr.shape))
    if not np.all(np.isfinite(arr)):
        raise ValueError("%s must be finite numbers" % name)
    lm = ffi.new("ft_landmarks *")
    for i in range(68):
        lm.pt[i].x = float(arr[i, 0])
        lm.pt[i].y = float(arr[i, 1])
    return lm


def _from_points(lm):
    return np.array([(lm.pt[i].x, lm.pt[i].y) for i in range(68)], dtype=np.float64)


def _path(path, name="path"):
    if not isinstance(path, (str, bytes, os.PathLike)):
        raise TypeError("%s must be a str, bytes or os.PathLike, not %s"
                        % (name, type(path).__name__))
    p = os.fsencode(os.fspath(path))
    if b"\0" in p:   # the C string would end there: another file (as open())
        raise ValueError("%s: embedded null byte in %r" % (name, path))
    return p


# --------------------------------------------------------------------------
# Image files
# --------------------------------------------------------------------------


def load_image(path, max_pixels=0):
    """Read a PNG or JPEG (the library's loader: EXIF orientation applied,
    16-bit reduced, grey / alpha converted) into a new (H, W, 3) uint8 RGB
    array. max_pixels: refuse larger images (0 = the 100 MP default).
    Raises FileError (an OSError) for unreadable or corrupt files."""
    lib = _lib()
    cpath = _path(path)
    lo = ffi.new("ft_load_opts *")
    lib.ft_load_opts_init(lo)
    lo.max_pixels = _integer("max_pixels", max_pixels, 0, 2**63 - 1)
    out = ffi.new("ft_image **")
    st = lib.ft_image_load(cpath, lo, out)
    if st != 0:
        raise _file_error(st, "facetoon.load_image", cpath)
    img = out[0]
    try:
        if img.channels != 3:
            rgb = ffi.new("ft_image **")
            st = lib.ft_image_convert(img, 3, rgb)
            if st != 0:
                raise _file_error(st, "facetoon.load_image", cpath)
            lib.ft_image_destroy(img)
            img = rgb[0]
        return _to_array(img)
    finally:
        lib.ft_image_destroy(img)


def save_image(rgb, path, quality=92):
    """Write rgb ((H, W, 3) uint8) as PNG, or as JPEG when path ends in .jpg /
    .jpeg (quality 1..100); atomic: a failed write leaves no partial file."""
    lib = _lib()
    img, keep = _image(rgb)
    cpath = _path(path)
    quality = _integer("quality", quality, 1, 100)
    if cpath.lower().endswith((b".jpg", b".jpeg")):
        st = lib.ft_image_save_jpeg(img, quality, cpath)
    else:
        st = lib.ft_image_save_png(img, cpath)
    del keep
    if st != 0:
        raise _file_error(st, "facetoon.save_image", cpath)


# --------------------------------------------------------------------------
# Landmarks
# --------------------------------------------------------------------------


def landmarks(rgb, face=0):
    """The 68 iBUG landmarks of a face in rgb, as a (68, 2) float64 array of
    (x, y) pixel coordinates (0-based, centre of the top-left pixel = (0, 0)).

    face: which detected face, 0 = the largest (as ``facetoon landmarks``
    and ``--face N``). Raises NoFaceError (a ValueError) when there is none.
    The pipeline's detector + shape fit (those of render and animate)."""
    with Face(rgb, face=face, style="photo") as f:
        return f.landmarks


# --------------------------------------------------------------------------
# The pipeline: one photo, many frames
# --------------------------------------------------------------------------


class Face:
    """A face photo ready to animate: detection, landmark fit, resize and
    caricature are done once (ft_pipeline_create); render() and animate()
    then cost one frame / one animation each.

        face = facetoon.Face(rgb)                  # largest face
        happy = face.render({"happiness": 0.8})    # (H, W, 3) uint8
        face.animate("out.gif", {"surprise": 1}, duration=2)

    rgb: (H, W, 3) uint8 RGB. landmarks: a (68, 2) array on rgb to use
    instead of detecting. face: which detected face (0 = largest). size:
    longer side of the frames (0 = the photo's). exaggerate: caricature
    strength (1 = none, 0..3). style: "photo" or a toon preset
    (facetoon.styles()). A Face is used by one thread at a time (a lock
    serialises calls); distinct Faces run in parallel (the GIL is released).
    """

    def __init__(self, rgb, landmarks=None, face=0, size=0, exaggerate=1.0,
                 style="toon"):
        img, keep = _image(rgb)
        face = _integer("face", face, 0, _MAX_FACE)
        size = _integer("size", size, 0, _MAX_SIZE)
        if size and size < 16:
            raise ValueError("size must be 0 (the photo's) or in 16..%d, not %d"
                             % (_MAX_SIZE, size))
        lm = _points(landmarks) if landmarks is not None else None
        self._exaggerate = _number("exaggerate", exaggerate, 0.0, 3.0)
        self._style = style
        _style(style)
        self._keep = (_model(), None if lm is not None else _detector())
        self._pl = self._create(img, lm, face, size)
        self._lock = threading.Lock()
        del keep

    def _create(self, img, lm, face=0, size=0, controls=(1.0, 0.0, 0.0)):
        """A pipeline for img (landmarks lm, or detected), the Face's
        caricature and style, and run controls (eyes, mouth, brows)."""
        lib = _lib()
        create = _fn("ft_pipeline_create")
        po = ffi.new("ft_pipeline_opts *")
        lib.ft_pipeline_opts_init(po)
        po.face_index = face
        po.size = size
        if lm is not None:
            po.landmarks = lm
        else:
            po.detector = self._keep[1]
        po.model = self._keep[0]
        po.caricature.exaggerate = self._exaggerate
        style_b = ffi.new("char[]", _style(self._style))
        po.style = style_b
        po.eyes, po.mouth, po.brows = controls
        out = ffi.new("ft_pipeline **")
        st = create(img, po, out)
        if st != 0:
            raise _error(st, _c_detail(lib.ft_last_error()), "facetoon")
        return ffi.gc(out[0], lib.ft_pipeline_destroy)

    def _check(self, st, what):
        if st != 0:
            raise _error(st, _c_detail(_lib().ft_last_error()), what)

    def _live(self):
        if self._pl is None:
            raise ValueError("facetoon.Face: used after close()")
        return self._pl

    # The properties take the lock too: another thread's close() would free
    # the pipeline under them, its render(exaggerate=...) rebuild it.
    @property
    def width(self):
        with self._lock:
            return _lib().ft_pipeline_width(self._live())

    @property
    def height(self):
        with self._lock:
            return _lib().ft_pipeline_height(self._live())

    @property
    def landmarks(self):
        """The (68, 2) landmarks on the working-size photo."""
        lm = ffi.new("ft_landmarks *")
        with self._lock:
            _lib().ft_pipeline_landmarks(self._live(), lm)
        return _from_points(lm)

    @property
    def box(self):
        """The face box (x, y, w, h) on the working-size photo."""
        r = ffi.new("ft_rect *")
        with self._lock:
            _lib().ft_pipeline_box(self._live(), r)
        return (r.x, r.y, r.w, r.h)

    def _restyle(self, exaggerate, style):
        lib = _lib()
        if style is not None:
            _style(style)        # both checked before either is applied
        if exaggerate is not None:
            k = _number("exaggerate", exaggerate, 0.0, 3.0)
            if k != self._exaggerate:
                c = ffi.new("ft_caricature_opts *")
                lib.ft_caricature_opts_init(c)
                c.exaggerate = k
                self._check(lib.ft_pipeline_set_caricature(self._pl, c), "facetoon")
                self._exaggerate = k
        if style is not None and style != self._style:
            self._check(lib.ft_pipeline_set_style(self._pl, _style(style)), "facetoon")
            self._style = style

    def render(self, expr=None, eyes=1.0, mouth=0.0, brows=0.0, exaggerate=None,
               style=None, return_landmarks=False):
        """One frame: a new (height, width, 3) uint8 array (and, with
        return_landmarks, the (68, 2) landmarks as the frame shows them).

        expr: {"happiness": 0.8, ...} weights in 0..2 (facetoon.EXPRESSIONS);
        eyes: opening 0..2 (1 = the photo's); mouth: extra opening
        -0.5..0.8; brows: -1 (lowered) .. 1 (raised). exaggerate / style
        change the Face's caricature / style from now on (None = keep)."""
        lib = _lib()
        p = _params(expr, eyes, mouth, brows)
        with self._lock:
            pl = self._live()
            self._restyle(exaggerate, style)
            out = ffi.new("ft_image **")
            moved = ffi.new("ft_landmarks *")
            self._check(lib.ft_pipeline_render(pl, p, out, moved), "facetoon.render")
            try:
                frame = _to_array(out[0])
            finally:
                lib.ft_image_destroy(out[0])
        return (frame, _from_points(moved)) if return_landmarks else frame

    def animate(self, path, expr=None, duration=3.0, fps=25, eyes=1.0, mouth=0.0,
                brows=0.0, blink=True, seed=1, format=None, timeline=None,
                progress=None):
        """Write an animation to path: neutral -> expr -> hold -> neutral over
        `duration` seconds at `fps` (as ``facetoon animate --expr``), eyes /
        mouth / brows held throughout, natural blinks (seeded) unless
        blink=False. The format comes from path's extension (.gif .webp
        .mp4 .webm) or format= ("gif", ...); GIF and WebP loop forever.
        timeline: a JSON timeline (str) instead of expr/duration/fps/eyes/
        mouth/brows (see ``facetoon animate --timeline``).
        progress(done, total) is called after each frame; a true return
        value cancels (CancelledError), as does an exception it raises (that
        exception is re-raised), e.g. KeyboardInterrupt. Nothing appears at
        path unless the whole animation is written. Returns the number of
        frames rendered (a GIF or WebP file may hold fewer: identical frames
        merge).
        """
        return self._run(_anim_args(path, expr, duration, fps, eyes, mouth, brows,
                                    blink, seed, format, timeline, progress))

    def _run(self, args):
        """ft_pipeline_run with the checked arguments of _anim_args."""
        lib = _lib()
        run = _fn("ft_pipeline_run")
        cpath, ao, tl, controls, progress = args
        frames = lib.ft_timeline_frames(tl)
        state = {"exc": None}

        def onerror(exc_type, exc, tb):
            state["exc"] = exc if exc is not None else exc_type()
            return 1

        def cb(user, done, total):
            if progress is not None and progress(done, total):
                return 1
            return 0

        # Always a callback: it is where a pending KeyboardInterrupt surfaces.
        ccb = ffi.callback("int(void *, int, int)", cb, onerror=onerror)
        with self._lock:
            pl = self._live()
            if controls != (1.0, 0.0, 0.0):
                # The controls are the pipeline's (as `facetoon animate
                # --eyes ...`): a pipeline on this Face's working photo and
                # landmarks with them (no detection).
                lm = ffi.new("ft_landmarks *")
                lib.ft_pipeline_landmarks(pl, lm)
                pl = self._create(lib.ft_pipeline_image(pl), lm, controls=controls)
            st = run(pl, tl, ao, cpath, ccb, ffi.NULL)
            detail = _c_detail(lib.ft_last_error()) if st else ""
        if state["exc"] is not None:
            raise state["exc"]
        if st != 0:
            raise _error(st, detail, "facetoon.animate: %s" % (os.fsdecode(cpath),))
        return frames

    def close(self):
        """Free the pipeline now (it is also freed when the Face is collected)."""
        with self._lock:
            if self._pl is not None:
                pl, self._pl = self._pl, None
                ffi.release(pl)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _anim_args(path, expr, duration, fps, eyes, mouth, brows, blink, seed, format,
               timeline, progress):
    """animate's arguments, checked (before any detection): (path as bytes,
    ft_anim_opts, ft_timeline, (eyes, mouth, brows), progress)."""
    lib = _lib()
    cpath = _path(path)
    ao = ffi.new("ft_anim_opts *")
    lib.ft_anim_opts_init(ao)
    if format is None:
        ao.format = lib.ft_anim_format_from_path(cpath)
        if ao.format == 0:
            raise ValueError("cannot tell the animation format from %r: use a .gif, "
                             ".webp, .mp4 or .webm name or give format=" % (path,))
    else:
        if not isinstance(format, str):
            raise TypeError("format must be a string, not %s" % type(format).__name__)
        ao.format = lib.ft_anim_format_from_name(format.encode()) \
            if format.isascii() and "\0" not in format else 0
        if ao.format == 0:
            raise ValueError("format must be one of %s, not %r"
                             % (", ".join(_FORMATS), format))
    ao.loop_count = 0
    controls = (_number("eyes", eyes, 0.0, 2.0), _number("mouth", mouth, -0.5, 0.8),
                _number("brows", brows, -1.0, 1.0))
    if progress is not None and not callable(progress):
        raise TypeError("progress must be a callable progress(done, total) or None, not %s"
                        % type(progress).__name__)
    if timeline is not None:
        # what the timeline sets (as `facetoon animate --timeline` refuses
        # --duration, --fps, --seed, --eyes, ... beside it): not silently dropped
        given = [n for n, v, d in (("duration", duration, 3.0), ("fps", fps, 25),
                                   ("seed", seed, 1), ("eyes", eyes, 1.0),
                                   ("mouth", mouth, 0.0), ("brows", brows, 0.0))
                 if isinstance(v, bool) or not isinstance(v, _NUMBERS) or v != d]
        if given:
            raise ValueError("%s: set by the timeline (its duration, fps, seed and its "
                             "keyframes' eyes / mouth / brows), not both" % " / ".join(given))
    tl = _timeline(expr, duration, fps, blink, seed, timeline)
    return cpath, ao, tl, controls, progress


def _timeline(expr, duration, fps, blink, seed, timeline):
    lib = _lib()
    out = ffi.new("ft_timeline **")
    if timeline is not None:
        if not isinstance(timeline, str):
            raise TypeError("timeline must be a JSON string, not %s" % type(timeline).__name__)
        if expr is not None:
            raise ValueError("give expr or timeline, not both")
        data = timeline.encode()
        st = lib.ft_timeline_parse_json(data, len(data), out)
        if st != 0:
            raise _error(st, _c_detail(lib.ft_last_error()), "facetoon.animate: timeline")
        tl = ffi.gc(out[0], lib.ft_timeline_destroy)
        if not blink:
            lib.ft_timeline_set_blink(tl, 0)
        return tl
    duration = _number("duration", duration, 1e-3, 600.0)
    fps = _integer("fps", fps, 1, 120)
    seed = _integer("seed", seed, 0, 2**32 - 1)
    # Neutral -> expr -> hold -> neutral: the timeline of `facetoon animate`.
    st = lib.ft_timeline_create_default(_mix(expr), duration, fps, 0, 1 if blink else 0, out)
    if st != 0:
        raise _error(st, _c_detail(lib.ft_last_error()), "facetoon.animate: timeline")
    tl = ffi.gc(out[0], lib.ft_timeline_destroy)
    lib.ft_timeline_set_seed(tl, seed)
    return tl


# --------------------------------------------------------------------------
# One-call helpers
# --------------------------------------------------------------------------


def render(rgb, expr=None, eyes=1.0, mouth=0.0, brows=0.0, exaggerate=1.0,
           style="toon", landmarks=None, face=0):
    """One cartoon frame of the face in rgb: a new uint8 array of rgb's shape.

        out = facetoon.render(rgb, expr={"happiness": 0.8}, style="comic")

    See Face.render for expr / eyes / mouth / brows and Face for the rest.
    style="photo" with the neutral defaults returns the photo unchanged.
    Raises NoFaceError (a ValueError) when no face is found."""
    _params(expr, eyes, mouth, brows)    # checked before the detection
    return Face(rgb, landmarks=landmarks, face=face, exaggerate=exaggerate,
                style=style).render(expr, eyes, mouth, brows)


def animate(rgb, path, expr=None, duration=3.0, fps=25, eyes=1.0, mouth=0.0,
            brows=0.0, exaggerate=1.0, style="toon", size=0, landmarks=None,
            face=0, blink=True, seed=1, format=None, timeline=None, progress=None):
    """Write a looping animation of the face in rgb to path (GIF, WebP, MP4,
    WebM by extension); returns the number of frames rendered. size: longer side of the
    frames (0 = the photo's). See Face and Face.animate for the rest."""
    args = _anim_args(path, expr, duration, fps, eyes, mouth, brows, blink, seed,
                      format, timeline, progress)   # checked before the detection
    return Face(rgb, landmarks=landmarks, face=face, size=size, exaggerate=exaggerate,
                style=style)._run(args)
