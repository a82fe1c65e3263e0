"""Scene fuzzing (hypothesis): valid documents load, broken ones give one clear UserError line.

Most cases run in-process through parse_scene / load_scene (fast); test_main_* run main.py as
a subprocess for the end-to-end promise: exit code 2, one line on stderr, no traceback, no hang.
Profiles and strategies: tests/fuzz_support.py.
"""

from __future__ import annotations

import math
import os
import subprocess
import time
from pathlib import Path

import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from raytracer.core import loader as scene_loader
from raytracer.core.loader import load_scene, parse_scene
from raytracer.core.rules import MAX_LIGHTS, MAX_PLANES, MAX_SPHERES
from raytracer.errors import UserError, one_line
from tests.cli_runs import run_cli, run_process
from tests.fuzz_support import ARRAYS, KINDS, MESH_FILES, REQUIRED, examples, scene_dicts, to_toml
from tests.util import assert_one_line_error

ROOT = Path(__file__).resolve().parent.parent
FILE = "bad.toml"
MAX_MESSAGE = 400  # characters: a message names file, key and problem, it does not echo the input


def assert_clear(e: UserError, prefix: str) -> str:
    msg = str(e)
    assert "\n" not in msg and "\r" not in msg, repr(msg)
    assert msg.isprintable(), repr(msg)
    assert len(msg) <= MAX_MESSAGE, msg
    assert msg.startswith(prefix), (msg, prefix)
    return msg


# --- the fuzz schema follows the loader ------------------------------------------------------------


def test_fuzz_schema_lists_exactly_the_loaders_keys():
    loader = {
        "camera": scene_loader._CAMERA_KEYS,
        "render": scene_loader._RENDER_KEYS,
        "sky": scene_loader._SKY_KEYS,
        "sphere": scene_loader._SPHERE_KEYS,
        "plane": scene_loader._PLANE_KEYS,
        "light": scene_loader._LIGHT_KEYS,
        "mesh": scene_loader._MESH_KEYS,
    }
    assert set(KINDS) == set(scene_loader._TOP_KEYS)
    for table, keys in loader.items():
        assert set(KINDS[table]) == set(keys), f"add the new {table} keys to tests/fuzz_support.KINDS"


# --- valid documents ---------------------------------------------------------------------------------


def _finite_leaves(value) -> bool:
    if isinstance(value, (tuple, list)):
        return all(_finite_leaves(v) for v in value)
    if isinstance(value, float):
        return math.isfinite(value)
    return True


_CHOICES = {("tone_map", t) for t in ("clamp", "reinhard", "aces", "agx", "neutral")}


@examples(150)
@given(scene_dicts())
def test_valid_documents_load_with_finite_values(doc):
    s = parse_scene(doc, "ok.toml")
    assert len(s.spheres) == len(doc.get("sphere", []))
    for obj in (s.camera, s.render, s.sky, *s.spheres, *s.planes, *s.lights):
        for name, value in vars(obj).items():
            assert _finite_leaves(value), (name, value)
            # numbers only, but for a choice from a fixed list (the display's tone curve) and a file name
            assert not isinstance(value, str) or (name, value) in _CHOICES or name == "image", (name, value)
    for p in s.planes:
        assert math.isclose(math.hypot(*p.unit_normal), 1.0, rel_tol=1e-12)


@examples(40)
@given(doc=scene_dicts(max_meshes=2))
def test_valid_documents_survive_the_file_round_trip(tmp_path, doc):
    f = tmp_path / "scene.toml"
    f.write_text(to_toml(doc), encoding="utf-8")
    assert load_scene(f) == parse_scene(doc, f.as_posix())


# --- one key broken at a time: the message names exactly that key -------------------------------------

_BAD_TYPE = st.one_of(
    st.text(max_size=12),
    st.just({}),
    st.just({"x": 1}),
    st.datetimes(),
    st.dates(),
    st.times(),
    st.lists(st.integers(-5, 5), min_size=4, max_size=30),
    st.lists(st.floats(-1, 1), max_size=2),
    st.lists(st.text(max_size=3), min_size=3, max_size=3),
)
_NOT_A_NUMBER = st.sampled_from([math.nan, math.inf, -math.inf, 10**400, -(10**30), 0x7F * 10**5000])
_HUGE = st.one_of(st.floats(1.0000001e9, 1e300), st.floats(-1e300, -1.0000001e9), st.integers(10**9 + 1, 10**40))
_BAD_BY_KIND = {
    "num": _HUGE,
    "vec": st.one_of(_HUGE, _NOT_A_NUMBER).flatmap(lambda v: st.permutations([v, 0.0, 1.0])),
    "colour": st.one_of(st.permutations([-0.5, 0.0, 1.0]), st.permutations([math.nan, 0.0, 1.0])),
    "soc": st.one_of(st.floats(-1e9, -1e-9), st.permutations([-1.0, 0.0, 1.0])),
    "unit": st.one_of(st.floats(-1e9, -1e-12), st.floats(1.0000001, 1e9)),
    "pos": st.one_of(st.floats(-1e9, 0.0), st.floats(1e-300, 9.9e-10), st.floats(1.01e9, 1e300), st.integers(-5, 0)),
    "nonneg": st.one_of(st.floats(-1e9, -1e-12), st.floats(1.01e9, 1e300)),
    "fov": st.one_of(st.floats(-1e9, 0.0), st.floats(180.0, 1e9)),
    "glow_size": st.one_of(st.floats(-1e9, 0.0999999), st.floats(180.00001, 1e9)),
    "dusk_elevation": st.one_of(st.floats(-1e9, 0.0), st.floats(90.00001, 1e9)),
    "pixels": st.one_of(st.integers(-(10**6), 0), st.integers(16385, 10**30), st.floats(1.0, 100.0)),
    "bounces": st.one_of(st.integers(-(10**6), -1), st.integers(33, 10**30), st.floats(0.0, 5.0)),
    "normal": st.one_of(st.just([0, 0, 0]), st.just([0.0, -0.0, 0.0]), st.just([1e-170, 0.0, 1e-200])),
    "bool": st.one_of(st.integers(0, 1), st.floats(0, 1), st.sampled_from(["true", "yes"])),
    "materials": st.sampled_from(["", "File", "paint", "scenes", "file "]),
    "exposure": st.one_of(st.floats(-1e9, -20.000001), st.floats(20.000001, 1e9)),
    "tone_map": st.sampled_from(["", "Reinhard", "filmic", "aces ", "linear", "ACES"]),
    "intensity": st.one_of(st.floats(-1e9, -1e-12), st.floats(1.0000001e6, 1e300)),
    "rotation": st.one_of(st.floats(-1e9, -360.00001), st.floats(360.00001, 1e9)),
    "material": st.sampled_from(
        [
            {"paint": {"colour": 1}},
            {"paint": {"color": [-1, 0, 0]}},
            {"paint": 3},
            {"paint": {"ior": 0.0}},
            {"paint": {"reflectivity": 2.0}},
        ]
    ),
    "scale": st.one_of(
        st.sampled_from([0, 0.0, -0.0, 1e-10, -5e-10]),
        st.permutations([0.0, 1.0, 2.0]),
        st.permutations([1e-12, 1.0, -1.0]),
        _HUGE,
        st.one_of(_HUGE, _NOT_A_NUMBER).flatmap(lambda v: st.permutations([v, 1.0, 1.0])),
    ),
}
# A model file that is not there, not a model, of no known format, or no file name at all.
_BAD_FILE = st.one_of(
    st.sampled_from(["", "missing.obj", "no/such/dir/x.ply", "x.foo", "noext", ".", "/dev/null", "/dev/zero.stl"]),
    st.sampled_from(MESH_FILES).map(lambda f: f + ".missing.obj"),
    st.integers(),
    st.floats(),
    st.booleans(),
    st.just({}),
    st.lists(st.sampled_from(MESH_FILES), max_size=2),
)
_VEC_KINDS = {"vec", "colour", "normal"}


def _bad_value(kind: str) -> st.SearchStrategy:
    """Values the loader must refuse for a key of this kind: a wrong type, NaN/inf/huge, or out of range."""
    if kind == "bool":
        return st.one_of(_BAD_BY_KIND[kind], st.text(max_size=5), st.just({}), st.just([True]), _NOT_A_NUMBER)
    if kind == "file":
        return _BAD_FILE
    types = _BAD_TYPE
    if kind == "material":  # an empty table of material tables is valid: it overrides nothing
        types = types.filter(lambda v: v != {})
    if kind in _VEC_KINDS:  # a bare number is the wrong type for a vector
        types = st.one_of(types, st.floats(-1, 1), st.integers(0, 3))
    return st.one_of(types, _NOT_A_NUMBER, _BAD_BY_KIND[kind])


@st.composite
def one_bad_key(draw):
    doc = draw(scene_dicts(max_spheres=3, max_planes=2, max_lights=2))
    table = draw(st.sampled_from(sorted(KINDS)))
    key = draw(st.sampled_from(sorted(KINDS[table])))
    value = draw(_bad_value(KINDS[table][key]))
    if table in ARRAYS:
        items = doc.setdefault(table, [])
        if not items:
            items.append(_minimal(table))
        i = draw(st.integers(0, len(items) - 1))
        items[i] = {**items[i], key: value}
        path = f"{table}[{i}].{key}"
    else:
        doc[table] = {**doc.get(table, {}), key: value}
        path = f"{table}.{key}"
    return doc, path


def _minimal(table: str) -> dict:
    if table == "mesh":
        return {"file": MESH_FILES[0]}
    return {"position": [0, 0, 0], "radius": 1.0} if table == "sphere" else {"position": [0, 0, 0]}


@examples(300)
@given(one_bad_key())
def test_each_broken_key_is_named_in_one_line(case):
    doc, path = case
    with pytest.raises(UserError) as e:
        parse_scene(doc, FILE)
    assert_clear(e.value, f"{FILE}: {path}")


@examples(40)
@given(doc=scene_dicts(max_spheres=3), table=st.sampled_from(sorted(REQUIRED)), data=st.data())
def test_missing_required_key_is_named(doc, table, data):
    items = doc.setdefault(table, [])
    if not items:
        items.append(_minimal(table))
    i = data.draw(st.integers(0, len(items) - 1))
    key = data.draw(st.sampled_from(REQUIRED[table]))
    items[i] = {k: v for k, v in items[i].items() if k != key}
    with pytest.raises(UserError) as e:
        parse_scene(doc, FILE)
    assert "is required but missing" in assert_clear(e.value, f"{FILE}: {table}[{i}].{key}:")


@examples(60)
@given(doc=scene_dicts(max_spheres=2), table=st.sampled_from(["", *sorted(KINDS)]), key=st.text(max_size=80))
def test_unknown_keys_are_named_escaped_and_short(doc, table, key):
    allowed = set(KINDS) if not table else set(KINDS[table])
    assume(key not in allowed)
    if not table:
        doc[key] = 1
        prefix = f"{FILE}: "
    elif table in ARRAYS:
        doc[table] = (doc.get(table) or [_minimal(table)])[:1]
        doc[table][0] = {**doc[table][0], key: 1}
        prefix = f"{FILE}: {table}[0]."
    else:
        doc[table] = {**doc.get(table, {}), key: 1}
        prefix = f"{FILE}: {table}."
    with pytest.raises(UserError) as e:
        parse_scene(doc, FILE)
    assert "unknown key" in assert_clear(e.value, prefix)


_NOT_A_TABLE = st.one_of(st.integers(), st.text(max_size=5), st.lists(st.integers(), max_size=3), st.booleans())


@examples(40)
@given(doc=scene_dicts(max_spheres=2), table=st.sampled_from(sorted(KINDS)), value=_NOT_A_TABLE, data=st.data())
def test_wrong_containers_are_named(doc, table, value, data):
    if table in ARRAYS and isinstance(value, list):
        if not value:
            return  # an empty array of tables is valid
        doc[table], path, problem = value, f"{table}[0]", "must be a table"
    elif table in ARRAYS and data.draw(st.booleans()):
        doc[table] = [_minimal(table), value]
        path, problem = f"{table}[1]", "must be a table"
    elif table in ARRAYS:
        doc[table], path, problem = value, table, "array of tables"
    else:
        doc[table], path, problem = value, table, "must be a table"
    with pytest.raises(UserError) as e:
        parse_scene(doc, FILE)
    assert problem in assert_clear(e.value, f"{FILE}: {path}:")


@pytest.mark.parametrize("table,limit", [("sphere", MAX_SPHERES), ("plane", MAX_PLANES), ("light", MAX_LIGHTS)])
def test_more_objects_than_the_limit_are_refused_before_validation(table, limit):
    doc = {table: [{"junk": "never looked at"}] * (limit + 1)}
    t = time.perf_counter()
    with pytest.raises(UserError) as e:
        parse_scene(doc, FILE)
    assert time.perf_counter() - t < 1.0
    assert f"at most {limit}" in assert_clear(e.value, f"{FILE}: {table}:")


def test_huge_arrays_are_refused_fast():
    doc = {"sphere": [{"position": [0.0] * 10**6, "radius": 1.0}], "camera": {"position": list(range(10**6))}}
    t = time.perf_counter()
    with pytest.raises(UserError) as e:
        parse_scene(doc, FILE)
    assert time.perf_counter() - t < 0.5
    assert "1000000 elements" in assert_clear(e.value, f"{FILE}: camera.position:")


# --- anything at all: a Scene or a UserError, nothing else --------------------------------------------

_KEYS = st.one_of(st.sampled_from(sorted({k for t in KINDS.values() for k in t} | set(KINDS))), st.text(max_size=6))
_LEAF = st.one_of(
    st.booleans(),
    st.integers(),
    st.floats(),
    st.text(max_size=8),
    st.datetimes(),
    st.dates(),
    st.times(),
    st.integers(-(10**400), 10**400),
    st.floats(-1e12, 1e12),
)
_JUNK = st.recursive(
    _LEAF,
    lambda inner: st.one_of(st.lists(inner, max_size=5), st.dictionaries(_KEYS, inner, max_size=5)),
    max_leaves=25,
)


@examples(300)
@given(st.dictionaries(_KEYS, _JUNK, max_size=6))
def test_arbitrary_documents_give_a_scene_or_one_line(doc):
    try:
        parse_scene(doc, FILE)
    except UserError as e:
        assert_clear(e, f"{FILE}: ")


@examples(150)
@given(
    doc=scene_dicts(max_spheres=3, max_planes=2, max_lights=2),
    path=st.lists(st.integers(0, 50), max_size=4),
    junk=_JUNK,
)
def test_valid_documents_with_junk_spliced_in_give_a_scene_or_one_line(doc, path, junk):
    node = doc
    for step in path:  # walk down to some table or array and replace one entry with junk
        children = list(node.items()) if isinstance(node, dict) else list(enumerate(node))
        if not children:
            break
        k, child = children[step % len(children)]
        if not isinstance(child, (dict, list)) or not child:
            node[k] = junk
            break
        node = child
    else:
        if isinstance(node, dict) and node:
            node[next(iter(node))] = junk
    try:
        parse_scene(doc, FILE)
    except UserError as e:
        assert_clear(e, f"{FILE}: ")


_TOML_ALPHABET = st.sampled_from(
    list("[]{}=,.\"'#\n\t 0123456789+-_eE.xobinfa:TZ") + ["\\", "\x00", "\u00e9", "\ud7ff"]
)
_TOML_WORDS = st.sampled_from(
    [
        "[[sphere]]\n",
        "[camera]\n",
        "position = [0, 1, 2]\n",
        "radius = 1\n",
        "nan",
        "inf",
        "1e400",
        "0x" + "f" * 40,
        "= ",
        '"\\u0000"',
        "[[",
        "]]",
        "{",
        "}",
        "1979-05-27",
        "\n",
        "'''",
        '"""',
        "9" * 5000,
    ]
)
_TOML_TEXT = st.one_of(st.text(_TOML_ALPHABET, max_size=200), st.lists(_TOML_WORDS, max_size=25).map("".join))


@examples(200)
@given(data=st.one_of(st.binary(max_size=300), _TOML_TEXT.map(lambda t: t.encode("utf-8", "surrogatepass"))))
def test_arbitrary_files_give_a_scene_or_one_line(tmp_path, data):
    f = tmp_path / "fuzz.toml"
    f.write_bytes(data)
    try:
        load_scene(f)
    except UserError as e:
        assert_clear(e, f"{f}: ")


# --- files that are not scene files -----------------------------------------------------------------


def _load_error(path) -> str:
    t = time.perf_counter()
    with pytest.raises(UserError) as e:
        load_scene(path)
    assert time.perf_counter() - t < 5.0, "never a hang"
    return assert_clear(e.value, one_line(str(path)))


def test_empty_file_is_valid_but_whitespace_only_and_bom_are_reported(tmp_path):
    (tmp_path / "empty.toml").write_bytes(b"")
    assert load_scene(tmp_path / "empty.toml").spheres == ()
    (tmp_path / "blank.toml").write_bytes(b"\n\n   \n# only a comment\n")
    assert load_scene(tmp_path / "blank.toml").planes == ()
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf[camera]\n")
    assert "malformed TOML" in _load_error(tmp_path / "bom.toml")


def test_non_utf8_names_line_and_byte(tmp_path):
    f = tmp_path / "latin1.toml"
    f.write_bytes(b"[camera]\n# caf\xe9\n")
    assert "not UTF-8 text (line 2, byte 14)" in _load_error(f)


def test_directory_missing_file_and_bad_names(tmp_path):
    assert "is a directory" in _load_error(tmp_path)
    assert "no such file" in _load_error(tmp_path / "missing.toml")
    assert "no such file" in _load_error(tmp_path / "missing" / "deeper.toml")
    assert "not a valid file name" in _load_error(str(tmp_path / "nul\x00.toml"))
    (tmp_path / "plain").write_text("")
    assert "cannot read" in _load_error(tmp_path / "plain" / "below-a-file.toml")  # ENOTDIR


def test_symlink_loop_is_one_line(tmp_path):
    (tmp_path / "a.toml").symlink_to(tmp_path / "b.toml")
    (tmp_path / "b.toml").symlink_to(tmp_path / "a.toml")
    assert "loop of symbolic links" in _load_error(tmp_path / "a.toml")
    (tmp_path / "dangling.toml").symlink_to(tmp_path / "nowhere.toml")
    assert "no such file" in _load_error(tmp_path / "dangling.toml")


def test_fifo_and_devices_do_not_hang(tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)  # nobody ever writes: a plain open() would block forever
    assert "not a regular file" in _load_error(fifo)
    for device in ("/dev/zero", "/dev/urandom", "/dev/null"):
        if os.path.exists(device):
            assert "not a regular file" in _load_error(device)


def test_unreadable_file(tmp_path, monkeypatch):
    f = tmp_path / "locked.toml"
    f.write_text("")
    real_open = os.open

    def refuse(path, flags, *args, **kwargs):  # root ignores chmod 000, so refuse as the kernel would
        if Path(path) == f:
            raise PermissionError(13, "Permission denied", str(path))
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(scene_loader.os, "open", refuse)
    assert "cannot read: Permission denied" in _load_error(f)


def test_oversized_files_are_refused_without_reading(tmp_path):
    f = tmp_path / "huge.toml"
    with open(f, "wb") as out:  # sparse: costs no disk
        out.truncate(scene_loader.MAX_SCENE_BYTES + 1)
    assert "too large for a scene file" in _load_error(f)


def test_pathological_toml_is_one_line(tmp_path):
    cases = {
        "deep.toml": "x = " + "[" * 5000 + "]" * 5000,
        "deep_tables.toml": "x = " + "{a = " * 3000 + "1" + "}" * 3000,
        "long_int.toml": "[camera]\nyaw = 1" + "0" * 5000 + "\n",
        "hex_int.toml": "[camera]\nyaw = 0x" + "f" * 5000 + "\n",
        "nan.toml": "[camera]\nfov = nan\n",
        "inf.toml": "[[sphere]]\nposition = [0, 0, 0]\nradius = inf\n",
        "dup.toml": "[camera]\nfov = 1\nfov = 2\n",
        "newline_key.toml": '[camera]\n"po\\nsi\\u001b[31mtion" = [0, 0, 0]\n',
        "long_key.toml": "[camera]\n" + "k" * 100_000 + " = 1\n",
        "nul.toml": "[camera]\nfov = 1\x00\n",
    }
    for name, text in cases.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
        _load_error(tmp_path / name)


@pytest.mark.soak  # a wall-clock bound (10 s): CI runs it alone (-m soak); it failed at 16 s beside a loaded machine
def test_ten_thousand_spheres_load_quickly(tmp_path):
    """10,000 spheres: within MAX_SPHERES since the BVH; one more is a clear error. Both fast."""
    body = "".join(f"[[sphere]]\nposition = [{i % 100}.0, {i // 100}.0, -20.0]\nradius = 0.4\n" for i in range(10_000))
    f = tmp_path / "many.toml"
    f.write_text(body)
    t = time.perf_counter()
    if MAX_SPHERES >= 10_000:
        assert len(load_scene(f).spheres) == 10_000  # rendering it: test_fuzz_render.py
    else:  # the limit of the uniform-array shader (before the BVH)
        assert f"at most {MAX_SPHERES}" in _load_error(f)
    assert time.perf_counter() - t < 10.0
    f.write_text(body * (MAX_SPHERES // 10_000 + 1))
    assert f"at most {MAX_SPHERES} are supported" in _load_error(f)


# --- end to end: main.py -----------------------------------------------------------------------------


def run_main(*args: str, timeout: float = 60, process: bool = False) -> subprocess.CompletedProcess:
    """`python main.py ARGS` without a display: in this process (tests/cli_runs.py), or with process=True
    a real one, killed after `timeout` s (for inputs that could hang a read)."""
    return run_process(*args, timeout=timeout) if process else run_cli(*args)


def test_main_exits_2_with_one_line_for_files_that_are_not_scenes(tmp_path):
    (tmp_path / "bytes.toml").write_bytes(b"\xff\xfe[camera]\n")
    (tmp_path / "loop.toml").symlink_to(tmp_path / "loop.toml")
    os.mkfifo(tmp_path / "fifo.toml")
    (tmp_path / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000)
    (tmp_path / "digits.toml").write_text("[render]\nwidth = 1" + "0" * 5000 + "\n")
    (tmp_path / "key.toml").write_text('[camera]\n"a\\nb" = 1\n')
    out = tmp_path / "out.png"
    cases = [
        ("bytes.toml", "not UTF-8"),
        ("loop.toml", "loop of symbolic links"),
        ("fifo.toml", "not a regular file"),
        (".", "is a directory"),
        ("missing.toml", "no such file"),
        ("deep.toml", "nested too deeply"),
        ("digits.toml", "malformed TOML"),
        ("key.toml", 'camera."a\\nb": unknown key'),
    ]
    for name, problem in cases:
        hangs = name == "fifo.toml"  # a FIFO could hang a read: a process of its own, with a timeout
        r = run_main("--scene", str(tmp_path / name), "--output", str(out), timeout=30, process=hangs)
        assert_one_line_error(r, 2, str(tmp_path / name), problem)
    assert not out.exists()


@examples(6)
@given(case=one_bad_key())
def test_main_exits_2_naming_the_broken_key(tmp_path, case):
    doc, path = case
    f = tmp_path / "fuzzed.toml"
    f.write_text(to_toml(doc), encoding="utf-8")
    with pytest.raises(UserError) as e:  # in-process first: a clearer failure if the two ever differ
        load_scene(f)
    assert_clear(e.value, f"{f}: {path}")
    r = run_main("--scene", str(f), "--output", str(tmp_path / "o.png"), timeout=30)
    assert_one_line_error(r, 2, f"{f}: {path}")


def test_main_control_characters_in_names_stay_on_one_line(tmp_path):
    odd = tmp_path / "new\nline\x1b[31m.toml"
    assert_one_line_error(run_main("--scene", str(odd), "--output", str(tmp_path / "o.png")), 2, "no such file", "\\n")
    assert_one_line_error(run_main("--output", str(tmp_path / "a\nb" / "x.png")), 2, "does not exist", "a\\nb")
    assert_one_line_error(run_main("--renderer", "x\ny"), 2, "invalid choice", "x\\ny")


def test_main_time_flag_must_keep_orbits_finite():
    # orbit_speed * time used to reach inf, and math.cos(inf) raised ValueError
    assert_one_line_error(run_main("--time", "1e300", "--output", "x.png"), 2, "--time", "1e+09")
