"""The facetoon binding: what each call returns, on the sample photo and on
images made here; every bad argument raises."""
import json
import os
import shutil
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import facetoon
from facetoon import _ffi


# --------------------------------------------------------------------------
# Loading and the declarations


def test_struct_layouts_match_the_c_compiler():
    exe = os.environ.get("FT_ABI_LAYOUT")
    if not exe:
        pytest.skip("FT_ABI_LAYOUT is not set (ctest's python_pytest sets it)")
    ref = json.loads(subprocess.run([exe], check=True, capture_output=True,
                                    text=True).stdout)
    ffi = _ffi.ffi
    for name in _ffi.CHECKED_STRUCTS:
        t = ffi.typeof(name)
        assert ffi.sizeof(t) == ref[name]["size"], name
        for field, off in ref[name]["fields"].items():
            if field == "reserved":
                # new fields carved out of the reserved tail keep the size
                # and the other offsets: the binding leaves them at their
                # *_init values, so an older declaration stays safe
                assert ffi.offsetof(t, field) <= off, (name, field)
            else:
                assert ffi.offsetof(t, field) == off, (name, field)
        # every field the binding declares is one of the C struct's
        assert {f for f, _ in t.fields} <= set(ref[name]["fields"]), name
    assert list(_ffi.STATUS_NAMES) == ref["statuses"]
    assert list(facetoon.EXPRESSIONS) == ref["expressions"]
    c = ref["constants"]
    assert c["FT_MAX_DIM"] == facetoon._core._MAX_DIM
    assert c["FT_NLANDMARKS"] == 68 and c["FT_EXPR_COUNT"] == 6
    assert c["FT_ANIM_UNKNOWN"] == 0


def test_library_is_the_one_asked_for():
    want = os.environ.get("FACETOON_LIBRARY")
    if want:
        assert facetoon.library_path() == want
    assert facetoon.version() == "0.2.0"
    assert facetoon.styles()[0] == "photo" and "toon" in facetoon.styles()


def test_missing_library_is_a_clear_oserror(tmp_path):
    code = ("import facetoon, sys\n"
            "try:\n    facetoon.version()\n"
            "except OSError as e:\n    print(e); sys.exit(3)\n")
    env = dict(os.environ, FACETOON_LIBRARY=str(tmp_path / "nope.so"))
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert r.returncode == 3, r.stderr
    assert "FACETOON_LIBRARY" in r.stdout and "nope.so (absent)" in r.stdout


def _which_library(env, cwd):
    code = "import facetoon; print(facetoon.library_path())"
    env = {k: v for k, v in env.items() if v is not None}
    r = subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_lookup_through_pkg_config_then_the_system_loader(tmp_path):
    lib = os.environ.get("FACETOON_LIBRARY")
    if not lib:
        pytest.skip("FACETOON_LIBRARY is not set (ctest's python_pytest sets it)")
    import facetoon as pkg
    if os.path.isfile(os.path.join(os.path.dirname(os.path.dirname(
            os.path.dirname(os.path.abspath(pkg.__file__)))), "include", "facetoon", "core.h")):
        pytest.skip("imported from the source checkout: the build tree comes first")
    if shutil.which("pkg-config") is None:
        pytest.skip("no pkg-config command (scripts/setup.sh installs pkg-config)")
    libdir = os.path.dirname(os.path.abspath(lib))
    if not os.path.exists(os.path.join(libdir, "libfacetoon.so.2")):
        pytest.skip("no libfacetoon.so.2 next to %s" % lib)
    (tmp_path / "facetoon.pc").write_text(
        "libdir=%s\nName: facetoon\nDescription: test\nVersion: 0.1.0\n"
        "Libs: -L${libdir} -lfacetoon\n" % libdir)
    env = dict(os.environ, FACETOON_LIBRARY=None, PKG_CONFIG_PATH=str(tmp_path))
    assert _which_library(env, tmp_path) == os.path.join(libdir, "libfacetoon.so.2")
    # no pkg-config answer: the loader's search path (LD_LIBRARY_PATH here)
    env.update(PKG_CONFIG_PATH=None, PKG_CONFIG_LIBDIR=str(tmp_path / "none"),
               LD_LIBRARY_PATH=libdir)
    assert _which_library(env, tmp_path) == "libfacetoon.so.2"


# --------------------------------------------------------------------------
# Input checks


@pytest.mark.parametrize("bad, exc, words", [
    ([[[0, 0, 0]]], TypeError, "numpy.ndarray"),
    (np.zeros((64, 64, 3), np.float32), TypeError, "dtype uint8"),
    (np.zeros((64, 64, 3), np.uint16), TypeError, "dtype uint8"),
    (np.zeros((64, 64), np.uint8), ValueError, "shape (H, W, 3)"),
    (np.zeros((64, 64, 4), np.uint8), ValueError, "shape (H, W, 3)"),
    (np.zeros((0, 64, 3), np.uint8), ValueError, "width and height"),
    (np.zeros((64, 64, 3), np.uint8)[:, ::2], ValueError, "C-contiguous"),
    (np.zeros((64, 64, 3), np.uint8)[::-1], ValueError, "C-contiguous"),
    (np.asfortranarray(np.zeros((64, 64, 3), np.uint8)), ValueError, "C-contiguous"),
    (np.zeros((64, 64, 6), np.uint8)[:, :, ::2], ValueError, "C-contiguous"),
])
def test_bad_images_raise(bad, exc, words):
    for call in (facetoon.landmarks, facetoon.render, facetoon.save_image):
        with pytest.raises(exc) as e:
            if call is facetoon.save_image:
                call(bad, "/nonexistent/x.png")
            else:
                call(bad)
        assert words in str(e.value)


def test_bad_arguments_raise(sample, tmp_path):
    with pytest.raises(TypeError):
        facetoon.landmarks(sample, face="0")
    with pytest.raises(ValueError):
        facetoon.landmarks(sample, face=-1)
    face = facetoon.Face(sample, style="photo")
    for kw, exc in [({"expr": {"boredom": 1}}, ValueError), ({"expr": {"happiness": 2.5}}, ValueError),
                    ({"expr": {"happiness": float("nan")}}, ValueError),
                    ({"expr": "happiness"}, TypeError), ({"expr": {1: 1}}, TypeError),
                    ({"expr": {"happy": 1, "happiness": 0.5}}, ValueError),
                    ({"eyes": 3}, ValueError), ({"mouth": 1}, ValueError),
                    ({"brows": -2}, ValueError), ({"eyes": "1"}, TypeError),
                    ({"style": "cubist"}, ValueError), ({"style": None, "exaggerate": 4},
                                                        ValueError)]:
        with pytest.raises(exc):
            face.render(**kw)
    with pytest.raises(ValueError, match="style must be one of"):
        facetoon.Face(sample, style="oil")
    with pytest.raises(ValueError, match=r"\(68, 2\)"):
        facetoon.Face(sample, landmarks=np.zeros((5, 2)))
    out = tmp_path / "a.gif"
    for kw, exc in [({"fps": 0}, ValueError), ({"fps": 2.5}, TypeError),
                    ({"duration": 0}, ValueError), ({"duration": 601}, ValueError),
                    ({"format": "avi"}, ValueError), ({"timeline": "{"}, facetoon.FileError)]:
        with pytest.raises(exc):
            face.animate(out, **kw)
    with pytest.raises(ValueError, match="format"):
        face.animate(tmp_path / "a.avi")
    assert not os.listdir(tmp_path)


def test_library_errors_carry_status_and_detail(tmp_path):
    with pytest.raises(facetoon.FileError) as e:
        facetoon.load_image(tmp_path / "missing.png")
    assert e.value.status == "FT_ERR_IO" and isinstance(e.value, OSError)
    assert "missing.png" in str(e.value) and "[FT_ERR_IO" in str(e.value)
    # the library's reason, the path once
    assert "No such file or directory" in str(e.value)
    assert str(e.value).count("missing.png") == 1
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    with pytest.raises(facetoon.FileError) as e:
        facetoon.load_image(junk)
    assert e.value.status in ("FT_ERR_CORRUPT", "FT_ERR_TRUNCATED", "FT_ERR_FORMAT")


# --------------------------------------------------------------------------
# Image files


def test_save_and_load_round_trip(tmp_path):
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, size=(37, 53, 3), dtype=np.uint8)
    facetoon.save_image(img, tmp_path / "x.png")
    back = facetoon.load_image(tmp_path / "x.png")
    assert back.dtype == np.uint8 and back.flags.c_contiguous
    assert np.array_equal(back, img)
    # a row-strided view (a crop) is read in place, without a copy
    big = rng.integers(0, 256, size=(80, 90, 3), dtype=np.uint8)
    crop = big[10:47, 20:73]
    facetoon.save_image(crop, str(tmp_path / "crop.png"))
    assert np.array_equal(facetoon.load_image(str(tmp_path / "crop.png")), crop)


# --------------------------------------------------------------------------
# Landmarks


def _cli_points(cli, path):
    out = subprocess.run([cli, "landmarks", path], check=True, capture_output=True,
                         text=True).stdout.split("{")[1].split("}")[0]
    return np.array([[float(v) for v in line.split()] for line in out.strip().splitlines()])


def test_landmarks_match_the_cli(sample, sample_path, sample_landmarks, cli):
    pts = sample_landmarks
    assert pts.shape == (68, 2) and pts.dtype == np.float64
    ref = _cli_points(cli, sample_path)
    assert ref.shape == (68, 2)
    # the same detector and fit: equal to the CLI's 3 printed decimals
    assert np.max(np.abs(pts - ref)) <= 0.0006
    # and a face: eyes above the nose tip above the mouth, inside the photo
    h, w = sample.shape[:2]
    assert np.all((pts >= 0) & (pts < [w, h]))
    assert pts[36:48, 1].mean() < pts[30, 1] < pts[48:68, 1].mean()


def test_landmarks_of_a_crop_and_its_copy_are_equal(sample):
    crop = sample[20:420, 60:460]          # a view: rows 1536 bytes apart
    assert not crop.flags.c_contiguous
    a = facetoon.landmarks(crop)
    b = facetoon.landmarks(np.ascontiguousarray(crop))
    assert np.array_equal(a, b)


def test_no_face_is_a_valueerror():
    blank = np.full((240, 320, 3), 128, np.uint8)
    with pytest.raises(ValueError) as e:
        facetoon.landmarks(blank)
    assert isinstance(e.value, facetoon.NoFaceError)
    assert e.value.status == "FT_ERR_NO_FACE" and "no face" in str(e.value)
    with pytest.raises(facetoon.NoFaceError):
        facetoon.render(blank)


def test_second_face_that_is_not_there(sample):
    with pytest.raises(facetoon.NoFaceError, match="only 1 face found"):
        facetoon.landmarks(sample, face=1)


def test_threads_share_the_detector(sample, sample_landmarks):
    res = [None] * 3

    def work(i):
        res[i] = facetoon.landmarks(sample)

    ts = [threading.Thread(target=work, args=(i,)) for i in range(3)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for r in res:
        assert np.array_equal(r, sample_landmarks)


# --------------------------------------------------------------------------
# Render


def _mouth_box(pts, shape, pad=0.35):
    m = pts[48:68]
    x0, y0 = m.min(axis=0)
    x1, y1 = m.max(axis=0)
    px, py = pad * (x1 - x0), pad * (y1 - y0) + 4
    h, w = shape[:2]
    return (slice(max(0, int(y0 - py)), min(h, int(y1 + py) + 1)),
            slice(max(0, int(x0 - px)), min(w, int(x1 + px) + 1)))


def test_photo_style_neutral_is_the_input(sample):
    out = facetoon.render(sample, style="photo")
    assert out.shape == sample.shape and out.dtype == np.uint8
    assert np.array_equal(out, sample)
    assert not np.shares_memory(out, sample)


def test_happiness_moves_the_mouth_only(sample, sample_landmarks):
    face = facetoon.Face(sample, style="photo")
    neutral, lm0 = face.render(return_landmarks=True)
    happy, lm1 = face.render({"happiness": 0.8}, return_landmarks=True)
    assert happy.shape == sample.shape and happy.dtype == np.uint8
    diff = np.abs(happy.astype(np.int16) - neutral.astype(np.int16)).max(axis=2)
    box = _mouth_box(sample_landmarks, sample.shape)
    assert diff[box].mean() > 3.0                      # the mouth changed
    # the lip corners (48, 54) rise, the mouth widens
    assert lm1[48, 1] < lm0[48, 1] - 1 and lm1[54, 1] < lm0[54, 1] - 1
    assert lm1[54, 0] - lm1[48, 0] > lm0[54, 0] - lm0[48, 0]
    # far from the face nothing moves: the top rows and the bottom corners
    assert np.array_equal(happy[:40], sample[:40])
    assert np.array_equal(happy[-60:, :60], sample[-60:, :60])


def test_toon_style_and_controls(sample):
    face = facetoon.Face(sample)                       # style "toon"
    toon = face.render()
    assert toon.shape == sample.shape and toon.dtype == np.uint8
    assert np.abs(toon.astype(int) - sample.astype(int)).mean() > 2  # a cartoon pass ran
    shut = face.render(eyes=0.0)
    lm = face.landmarks
    eyes = (slice(int(lm[36:48, 1].min()) - 6, int(lm[36:48, 1].max()) + 7),
            slice(int(lm[36:48, 0].min()) - 6, int(lm[36:48, 0].max()) + 7))
    d_eyes = np.abs(shut.astype(int) - toon.astype(int))[eyes].mean()
    assert d_eyes > 3.0
    # style / exaggerate switched on the same Face
    photo = face.render(style="photo")
    assert np.array_equal(photo, sample)
    car = face.render(exaggerate=2.0)
    assert not np.array_equal(car, photo)
    assert np.array_equal(face.render(exaggerate=1.0), sample)


def test_render_is_the_clis(sample, sample_path, cli, tmp_path):
    out = tmp_path / "cli.png"
    subprocess.run([cli, "render", sample_path, "-o", str(out), "--expr",
                    "happiness=0.8,sadness=0.2", "--eyes", "0.7", "--brows", "0.4",
                    "--style", "comic", "--exaggerate", "1.5"], check=True)
    ours = facetoon.render(sample, {"happiness": 0.8, "sadness": 0.2}, eyes=0.7,
                           brows=0.4, style="comic", exaggerate=1.5)
    assert np.array_equal(ours, facetoon.load_image(out))


def test_animate_is_the_clis(sample, sample_path, cli, tmp_path):
    # same timeline, controls, blinks, writer: the same bytes
    for args, kw in [(["--expr", "anger=0.7"], {"expr": {"anger": 0.7}}),
                     (["--expr", "fear", "--eyes", "1.4", "--mouth", "0.2", "--brows",
                       "0.5", "--seed", "3"],
                      {"expr": {"fear": 1}, "eyes": 1.4, "mouth": 0.2, "brows": 0.5,
                       "seed": 3})]:
        a, b = tmp_path / "cli.gif", tmp_path / "py.gif"
        subprocess.run([cli, "animate", sample_path, "-o", str(a), "--duration", "3",
                        "--fps", "8", "--size", "120", "--quiet"] + args, check=True)
        assert facetoon.animate(sample, b, duration=3, fps=8, size=120, **kw) == 24
        assert a.read_bytes() == b.read_bytes(), args


def test_given_landmarks_skip_detection(sample, sample_landmarks):
    a = facetoon.render(sample, {"surprise": 1.0}, style="photo")
    b = facetoon.render(sample, {"surprise": 1.0}, style="photo",
                        landmarks=sample_landmarks)
    assert np.array_equal(a, b)
    # on a blank image given points still render (no detector involved)
    blank = np.full(sample.shape, 200, np.uint8)
    out = facetoon.render(blank, {"happiness": 1.0}, style="photo",
                          landmarks=sample_landmarks)
    assert np.array_equal(out, blank)                  # nothing to move in a flat image
    with pytest.raises(ValueError):
        facetoon.render(sample, landmarks=sample_landmarks + 5000.0)


def test_face_matches_module_landmarks(sample, sample_landmarks):
    with facetoon.Face(sample) as face:
        assert (face.width, face.height) == (sample.shape[1], sample.shape[0])
        assert np.allclose(face.landmarks, sample_landmarks, atol=1e-4)
        x, y, w, h = face.box
        assert w > 50 and h > 50
    with pytest.raises(ValueError, match="close"):
        face.render()


# --------------------------------------------------------------------------
# Animate


def _gif(path):
    Image = pytest.importorskip("PIL.Image", reason="Debian's python3-pil decodes the GIF")
    im = Image.open(path)
    frames, total = [], 0
    for i in range(im.n_frames):
        im.seek(i)
        frames.append(np.asarray(im.convert("RGB")))
        total += im.info.get("duration", 0)
    return im, frames, total


def test_animate_writes_a_looping_gif(sample, tmp_path):
    out = tmp_path / "smile.gif"
    n = facetoon.animate(sample, out, expr={"happiness": 0.8}, duration=2, fps=25,
                         size=160)
    assert n == 50
    im, frames, total = _gif(out)
    assert im.format == "GIF" and im.info.get("loop") == 0      # loops forever
    assert frames[0].shape == (160, 160, 3)
    assert total == 2000                                          # 50 frames of 40 ms
    # identical neighbours are merged by the writer (the hold between 0.6 s
    # and 1.4 s): fewer stored frames than 50, but the mouth moves
    assert 5 <= len(frames) < 50
    lm = facetoon.Face(sample, size=160).landmarks
    box = _mouth_box(lm, (160, 160))
    d = [np.abs(f.astype(int) - frames[0].astype(int))[box].mean() for f in frames]
    assert max(d) > 4.0 and d[-1] < max(d) / 4   # a smile, nearly neutral again at the end


def test_animate_frame_count_of_a_ramp(sample, tmp_path):
    # a linear ramp: every frame differs from the last, so all are stored
    tl = json.dumps({"duration": 1, "fps": 12, "loop": False, "blink": False,
                     "keyframes": [{"t": 0, "expr": {}, "ease": "linear"},
                                   {"t": 1, "expr": {"surprise": 1.0}}]})
    face = facetoon.Face(sample, size=128, style="photo")
    out = tmp_path / "ramp.gif"
    assert face.animate(out, timeline=tl) == 12
    im, frames, total = _gif(out)
    assert len(frames) == 12 and total == 1000
    assert frames[0].shape == (128, 128, 3)


def test_animate_progress_and_cancel(sample, tmp_path):
    face = facetoon.Face(sample, size=96)
    seen = []
    assert face.animate(tmp_path / "p.webp", {"anger": 1}, duration=0.4, fps=10,
                        progress=lambda d, t: seen.append((d, t))) == 4
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert (tmp_path / "p.webp").stat().st_size > 0
    with pytest.raises(facetoon.CancelledError):
        face.animate(tmp_path / "c.gif", duration=1, fps=10, progress=lambda d, t: d >= 3)

    class Stop(Exception):
        pass

    def boom(d, t):
        raise Stop()

    with pytest.raises(Stop):
        face.animate(tmp_path / "e.gif", duration=1, fps=10, progress=boom)

    def ctrl_c(d, t):                     # what SIGINT raises in the callback
        if d == 2:
            os.kill(os.getpid(), signal.SIGINT)
        return False

    with pytest.raises(KeyboardInterrupt):
        face.animate(tmp_path / "k.gif", duration=1, fps=10, progress=ctrl_c)
    assert sorted(os.listdir(tmp_path)) == ["p.webp"]           # nothing half-written


def test_animate_into_a_missing_folder(sample, tmp_path):
    face = facetoon.Face(sample, size=64)
    with pytest.raises(facetoon.FileError) as e:
        face.animate(tmp_path / "no" / "such" / "dir.gif", duration=0.2, fps=10)
    assert isinstance(e.value, OSError) and "dir.gif" in str(e.value)


# --------------------------------------------------------------------------
# Arguments a Python user may pass by mistake: each raises, none is dropped


def test_one_call_helpers_check_arguments_before_detection(tmp_path):
    # a bad argument is its own error, not the NoFaceError of a blank image
    blank = np.full((64, 64, 3), 128, np.uint8)
    for kw, words in [({"expr": {"boredom": 1}}, "unknown expression"),
                      ({"mouth": 1}, "mouth must be")]:
        with pytest.raises(ValueError, match=words) as e:
            facetoon.render(blank, **kw)
        assert not isinstance(e.value, facetoon.NoFaceError)
    for kw, words in [({"format": "avi"}, "format must be"), ({"fps": 0}, "fps must be"),
                      ({"eyes": 3}, "eyes must be")]:
        with pytest.raises(ValueError, match=words) as e:
            facetoon.animate(blank, tmp_path / "a.gif", **kw)
        assert not isinstance(e.value, facetoon.NoFaceError)
    with pytest.raises(TypeError, match="progress must be"):
        facetoon.animate(blank, tmp_path / "a.gif", progress=5)


def test_timeline_refuses_what_it_sets(sample, tmp_path):
    # as `facetoon animate --timeline` refuses --duration, --fps, --seed, ...
    tl = json.dumps({"duration": 0.4, "fps": 5, "blink": False,
                     "keyframes": [{"t": 0, "expr": {}}, {"t": 0.4, "expr": {"happy": 1}}]})
    face = facetoon.Face(sample, size=64)
    for kw in ({"duration": 5}, {"fps": 50}, {"seed": 3}, {"duration": float("nan")},
               {"eyes": 0.5}):
        with pytest.raises(ValueError, match="set by the timeline") as e:
            face.animate(tmp_path / "t.gif", timeline=tl, **kw)
        assert next(iter(kw)) in str(e.value)
    assert not os.listdir(tmp_path)
    # the defaults (given or not) and blink=False go with it
    assert face.animate(tmp_path / "t.gif", timeline=tl, duration=3, fps=25, seed=1,
                        blink=False) == 2


def test_nul_in_a_path_or_a_name_is_refused(sample_path, tmp_path):
    # the C string would end at the NUL: another file, another name
    img = np.zeros((16, 16, 3), np.uint8)
    for p in (sample_path + "\0.x", os.fsencode(sample_path) + b"\0.x"):
        with pytest.raises(ValueError, match="null byte"):
            facetoon.load_image(p)
    with pytest.raises(ValueError, match="null byte"):
        facetoon.save_image(img, str(tmp_path / "x.png") + "\0.jpg")
    blank = np.full((64, 64, 3), 128, np.uint8)
    with pytest.raises(ValueError, match="null byte"):
        facetoon.animate(blank, str(tmp_path / "a.gif") + "\0.webp")
    with pytest.raises(ValueError, match="format must be"):
        facetoon.animate(blank, tmp_path / "a.bin", format="gif\0x")
    with pytest.raises(ValueError, match="unknown expression"):
        facetoon.render(blank, expr={"happy\0x": 1})
    assert not os.listdir(tmp_path)


def test_numbers_beyond_the_float_range_are_a_valueerror(sample):
    face = facetoon.Face(sample, size=64, style="photo")
    for kw in ({"eyes": 2 ** 1024}, {"brows": -(2 ** 1024)}, {"expr": {"fear": 10 ** 400}}):
        with pytest.raises(ValueError, match="must be a number in"):
            face.render(**kw)


def test_landmarks_must_be_numbers(sample, sample_landmarks):
    # numpy would read "12.5" strings, drop imaginary parts, take bools as 0/1
    for bad in (sample_landmarks.astype(str), sample_landmarks.astype(complex),
                sample_landmarks > 100, [(None, 1)] * 68):
        with pytest.raises(TypeError, match="array of numbers"):
            facetoon.Face(sample, landmarks=bad)
    ints = [tuple(int(v) for v in p) for p in sample_landmarks]   # a list of tuples
    assert facetoon.Face(sample, landmarks=ints, size=64).width == 64


def test_save_image_checks_quality_for_every_format(tmp_path):
    img = np.zeros((8, 8, 3), np.uint8)
    with pytest.raises(ValueError, match="quality"):
        facetoon.save_image(img, tmp_path / "x.png", quality=0)
    with pytest.raises(TypeError, match="quality"):
        facetoon.save_image(img, tmp_path / "x.png", quality="high")
    assert not os.listdir(tmp_path)


def test_face_index_and_size_take_the_clis_ranges(sample):
    # --face N: 0..100000 in every command; --size N: 16..8192
    with pytest.raises(facetoon.NoFaceError, match="only 1 face found"):
        facetoon.landmarks(sample, face=5000)
    with pytest.raises(ValueError, match=r"0\.\.100000"):
        facetoon.landmarks(sample, face=100001)
    for size in (8193, 65535):
        with pytest.raises(ValueError, match=r"0\.\.8192"):
            facetoon.Face(sample, size=size)
    with pytest.raises(ValueError, match=r"16\.\.8192"):
        facetoon.Face(sample, size=15)


def test_properties_wait_for_the_faces_lock(sample):
    # another thread's close() frees the pipeline (or render(exaggerate=)
    # rebuilds it): .landmarks / .box / .width must not read it meanwhile
    face = facetoon.Face(sample, size=64)
    got = []
    for prop in ("landmarks", "box", "width", "height"):
        face._lock.acquire()
        t = threading.Thread(target=lambda: got.append(getattr(face, prop)))
        t.start()
        t.join(0.3)
        busy = t.is_alive()
        face._lock.release()
        t.join()
        assert busy, prop
    assert len(got) == 4 and got[2] == 64


def test_a_refused_restyle_changes_nothing(sample):
    face = facetoon.Face(sample, style="photo")
    with pytest.raises(ValueError, match="style must be one of"):
        face.render(exaggerate=2.0, style="cubist")
    assert np.array_equal(face.render(), sample)      # still exaggerate 1, photo
