"""Codecs: the bound holds on every clip (fixtures, demo phrases, the corpus), the seed
codec is the thesis' algorithm, the container round-trips bit for bit and refuses damage
cleanly."""

import json
import struct
import zlib

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from core import fk, quat
from core.clip import Clip
from core.codec import compress, container, entropy, metrics, seam, seed
from core.io import FormatError, bvh, load
from core.skeleton import Skeleton
from tests.conftest import ASE_FILES, BVH_FILES, FIX_ASE, FIX_BVH, LAFAN_FILES, demo_file, ids, source, source_id

ANIMATED_ASE = [p for p in ASE_FILES if "ThreeCubes" not in p.name]
DEMOS = [demo_file("demo_step_touch"), demo_file("demo_box_turn")]
OWN = FIX_BVH + FIX_ASE + DEMOS  # what the project makes itself
# and every BVH and animated ASE of the corpus; LAFAN1's 4-8k-frame takes are the long sweep
CLIPS = OWN + BVH_FILES + [pytest.param(p, marks=pytest.mark.slow, id=p.name) for p in LAFAN_FILES] + ANIMATED_ASE


def frames_of(path) -> int:
    """A file's frame count from its text, without reading the motion (for parametrizing)."""
    import re

    head = path.read_bytes()[:200_000]
    m = re.search(rb"Frames:\s*(\d+)", head)
    if m:
        return int(m.group(1))
    from core.io import ase

    text = ase.decode(head)
    a = re.search(r"\*SCENE_FIRSTFRAME (\d+)", text)
    b = re.search(r"\*SCENE_LASTFRAME (\d+)", text)
    return int(b.group(1)) - int(a.group(1)) + 1 if a and b else 0


@pytest.mark.parametrize("path", CLIPS, ids=lambda p: p.name)
def test_seam_bound_holds_on_every_clip(path):
    clip = load(path)
    for bound in (0.01, 0.5):
        data = compress(clip, "seam", bound)
        decoded = container.loads(data).clip()
        err = metrics.error(clip, decoded)
        assert err.max <= bound, f"{err.max} cm > {bound} cm"
        assert decoded.n_frames == clip.n_frames


LOOSE = [
    "fixture:ase/biped.ase",
    "fixture:bvh/sine.bvh",
    "fixture:bvh/orders.bvh",
    "corpus:ase/assimp_MotionCaptureROM.ase",
    "corpus:bvh/fairmotion_sinusoidal.bvh",
]


@pytest.mark.parametrize("name", LOOSE, ids=[source_id(n) for n in LOOSE])
def test_loose_bounds_still_decode_to_rotations(name, tmp_path):
    # at a bound of metres every step widens as far as the metric allows; whole-quaternion
    # tracks once rounded to zero there and the BVH writer could not take them
    clip = load(source(name))
    for bound in (10.0, 100.0):
        decoded = container.loads(compress(clip, "seam", bound)).clip()
        np.testing.assert_allclose(np.linalg.norm(decoded.rotations, axis=-1), 1.0, atol=1e-6)
        assert metrics.error(clip, decoded).max <= bound
        bvh.write(decoded, tmp_path / "d.bvh")


@pytest.mark.parametrize(
    "name", ["demo:demo_box_turn", "corpus:bvh/bvh11_131_03.bvh"], ids=["demo_box_turn", "bvh11_131_03"]
)
def test_error_measured_on_the_written_bvh(tmp_path, name):
    clip = load(source(name))
    data = compress(clip, "seam", 0.01)
    (tmp_path / "c.seamz").write_bytes(data)
    out = tmp_path / "c.bvh"
    bvh.write(container.load(tmp_path / "c.seamz").clip(), out)
    assert metrics.error(clip, load(out)).max <= 0.01


@given(st.floats(1e-12, 1e6))
def test_the_recorded_error_is_rounded_up(x):
    r = seam.rounded_up(x)
    assert x <= r <= x * 1.01 and float(f"{r:.2e}") == r  # a bound, to 3 significant digits


@pytest.mark.parametrize("row_min", [0, 10**9], ids=["row-loop", "cumsum"])
@settings(max_examples=60, deadline=None)
@given(
    nb=st.integers(1, 12),
    block=st.sampled_from([1, 2, 3, 7, 64]),
    counts=st.tuples(*[st.integers(0, 5)] * 3),
    seed_=st.integers(0, 2**32 - 1),
)
def test_integrate_inverts_residuals(row_min, nb, block, counts, seed_):
    # both ways of integrating (rows added in a loop on big arrays, np.cumsum on small ones)
    # give back the columns the encoder's residuals came from
    rng = np.random.default_rng(seed_)
    orders = np.repeat([0, 1, 2], counts)
    n = rng.integers(-(2**20), 2**20, (nb * block, len(orders))).astype(np.int32)
    base = rng.integers(-(2**20), 2**20, len(orders)).astype(np.int32)
    r = entropy.residuals(n, base, orders, block).reshape(nb, block, len(orders))
    old, entropy.ROW_LOOP_MIN = entropy.ROW_LOOP_MIN, row_min
    try:
        x = entropy.integrate(r, base, (counts[0], counts[0] + counts[1]))
    finally:
        entropy.ROW_LOOP_MIN = old
    assert np.array_equal(x.reshape(n.shape), n)


FOUR_KINDS = ["fixture:bvh/orders.bvh", "corpus:bvh/creativeinquiry_05_20-mb.bvh"]


@pytest.mark.parametrize("name", FOUR_KINDS, ids=[source_id(n) for n in FOUR_KINDS])
def test_single_frame_decode_matches_full_decode(name):
    clip = load(source(name))  # all four track kinds
    packed = container.loads(compress(clip, "seam", 0.05))
    kinds = {t.kind for t in seam._tracks(clip)}
    assert kinds == {seam.XYZ, seam.ROTVEC, seam.QUAT, seam.TRANS}
    full = packed.clip()
    for f in sorted({0, 1, 2, 63, 64, 65, min(500, clip.n_frames - 2), clip.n_frames - 1}):
        rot, tr = packed.frame(f)
        np.testing.assert_allclose(rot, full.rotations[f], atol=1e-12)
        np.testing.assert_allclose(tr, full.translations[f], atol=1e-12)
    sp = container.loads(compress(clip, "seed"))
    full = sp.clip()
    for f in sorted({0, 7, 8, 9, 10, min(502, clip.n_frames - 2), clip.n_frames - 1}):
        rot, tr = sp.frame(f)
        np.testing.assert_allclose(rot, full.rotations[f], atol=1e-12)
        np.testing.assert_allclose(tr, full.translations[f], atol=1e-9)


def _still(path, frames):
    """A clip of the file's first pose held for `frames` frames: every track fixed."""
    c = load(path)
    return Clip(
        c.skeleton,
        np.repeat(c.rotations[:1], frames, 0),
        np.repeat(c.translations[:1], frames, 0),
        c.frame_time,
        meters_per_unit=c.meters_per_unit,
    )


def _half_still(path):
    """The clip with every joint above the hips held at its first pose: half the tracks fixed."""
    c = load(path)
    rot = c.rotations.copy()
    upper = [j for j, n in enumerate(c.skeleton.names) if not any(k in n for k in ("Leg", "Foot", "Toe", "Hip"))]
    rot[:, upper] = rot[:1, upper]
    return c.with_motion(rot, c.translations.copy())


@pytest.mark.parametrize(
    "make",
    [
        lambda: _half_still(source("demo:demo_step_touch")),  # the upper body fixed
        lambda: _still(source("demo:demo_box_turn"), 400),  # all fixed
        lambda: load(source("corpus:bvh/beemsoft_60_05_scaled.bvh")),  # 26 of 44 fixed
        lambda: _still(source("corpus:bvh/fairmotion_01_01.bvh"), 400),
    ],  # all fixed
    ids=["some_tracks_fixed", "all_tracks_fixed", "beemsoft", "fairmotion_still"],
)
def test_fixed_tracks_decode_as_the_whole_layout_does(make, monkeypatch):
    clip = make()
    data = compress(clip, "seam", 0.01)
    split = container.loads(data)
    assert split.decoder.varying is not split.decoder.layout  # the fixed tracks are set apart
    monkeypatch.setattr(seam.decoder, "FIXED_TRACKS_PAY", float("inf"))
    whole = container.loads(data)
    assert whole.decoder.varying is whole.decoder.layout
    a, b = split.clip(), whole.clip()
    np.testing.assert_allclose(a.rotations, b.rotations, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(a.translations, b.translations)
    assert metrics.error(clip, a).max <= 0.01
    for f in [0, 1, 63, 64, 65, clip.n_frames - 1]:
        rot, tr = split.frame(f)
        np.testing.assert_allclose(rot, a.rotations[f], rtol=0, atol=1e-12)
        np.testing.assert_allclose(tr, a.translations[f], rtol=0, atol=1e-12)


# --- the metric --------------------------------------------------------------------------


def _chain(frames=5, unit_cm=1.0):
    sk = Skeleton(
        ["root", "a", "b"],
        [-1, 0, 1],
        [[0, 0, 0], [0, 10, 0], [0, 10, 0]],
        [
            ("Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"),
            ("Zrotation", "Xrotation", "Yrotation"),
            (),
        ],
    )
    rot = np.tile([1.0, 0, 0, 0], (frames, 3, 1))
    tr = np.tile(sk.offsets, (frames, 1, 1))
    return Clip(sk, rot, tr, 1 / 30, meters_per_unit=unit_cm / 100)


def test_metric_against_a_hand_computation():
    orig = _chain()
    dec = Clip(
        orig.skeleton,
        orig.rotations.copy(),
        orig.translations.copy(),
        orig.frame_time,
        meters_per_unit=orig.meters_per_unit,
    )
    theta = 0.01
    dec.rotations[2, 1] = quat.from_axis_angle(np.array([0, 0, 1.0]), theta)
    e = metrics.error(orig, dec, shell_cm=3.0)
    # joint 'a' turned by theta about z: its x and y vertices (3 cm out) move 2*3*sin(theta/2);
    # the end site is 10 cm up a's y axis: its y vertex, 13 cm from the axis, moves the most
    assert e.per_joint_frame[2, 1] == pytest.approx(2 * 3 * np.sin(theta / 2), rel=1e-9)
    assert e.per_joint_frame[2, 2] == pytest.approx(2 * 13 * np.sin(theta / 2), rel=1e-9)
    assert e.max == pytest.approx(2 * 13 * np.sin(theta / 2), rel=1e-9)
    assert np.count_nonzero(e.per_joint_frame) == 2
    assert e.rotation_deg.max() == pytest.approx(np.degrees(theta))
    # real centimetres: the same clip in CMU units (5.644 cm per unit) has 5.644x the error
    big = metrics.error(
        _chain(unit_cm=5.644),
        Clip(orig.skeleton, dec.rotations, dec.translations, orig.frame_time, meters_per_unit=0.05644),
        shell_cm=3.0 * 5.644,
    )
    assert big.max == pytest.approx(5.644 * e.max, rel=1e-9)


def test_sizes_count_as_the_seed_and_acl_do():
    clip = load(source("corpus:bvh/fairmotion_01_01.bvh"))
    s = metrics.size(clip, 265205)  # ACL's bytes on this clip (ACL_BASELINE.md)
    assert s.raw_bytes == 4 * (4 * 31 + 3) * 2752
    assert s.bits_per_joint_sample == pytest.approx(24.87, abs=0.01)
    assert s.acl_equivalent_ratio == pytest.approx(12.87, abs=0.01)


# --- the seed codec ----------------------------------------------------------------------


def test_algorithm_3_1_quantisation():
    x = np.array([0.0, 0.5, -0.5, 0.999, -1.0, 0.123456])
    res = seed.quantize(x)
    # n = int(x * 32768); n += 32768; res = n & 65535
    expect = [(int(v * 32768) + 32768) & 65535 for v in x]
    assert res.tolist() == expect
    assert np.abs(seed.dequantize(res)[:4] - x[:4]).max() < 1 / 32768


def test_seed_kept_frames():
    k = seed.kept_frames(30).tolist()
    assert k == [0, 1, 2, 3, 4, 5, 8, 12, 16, 20, 24, 25, 26, 27, 28, 29]


def test_seed_decode_matches_a_hand_computation():
    F = 40
    clip = _chain(F)
    t = np.arange(F) / 10.0
    clip.rotations[:, 1] = quat.from_axis_angle(np.array([0.0, 0.0, 1.0]), np.sin(t))
    clip.translations[:, 0, 0] = 0.3 * np.sin(t)
    payload, params = seed.encode(clip)
    rot, tr = seed.Decoder(payload, params, clip.skeleton).all()
    deq = lambda q: np.array([((int(v * 32768) + 32768) & 65535) - 32768 for v in q]) / 32768.0
    kept = {f: deq(quat.unroll(clip.rotations[:, 1])[f]) for f in seed.kept_frames(F)}
    kept = {f: q / np.linalg.norm(q) for f, q in kept.items()}

    def squad_by_hand(q0, q1, q2, q3):
        # seed eq. 3.1-3.2 with unit quaternions as scipy-free 4-vectors
        def log(q):
            v = q[1:]
            n = np.linalg.norm(v)
            return v * np.arctan2(n, q[0]) / n if n > 1e-12 else v

        def exp(v):
            n = np.linalg.norm(v)
            return np.r_[np.cos(n), v * (np.sin(n) / n if n > 1e-12 else 1.0)]

        def mul(a, b):
            return quat.mul(a, b)

        inv = quat.inv
        s1 = mul(exp(-(log(mul(q2, inv(q1))) + log(mul(q0, inv(q1)))) / 4), q1)
        s2 = mul(exp(-(log(mul(q3, inv(q2))) + log(mul(q1, inv(q2)))) / 4), q2)

        def slerp(a, b, u):
            th = np.arccos(np.clip(np.dot(a, b), -1, 1))
            return a if th < 1e-9 else (np.sin((1 - u) * th) * a + np.sin(u * th) * b) / np.sin(th)

        return slerp(slerp(q1, q2, 0.5), slerp(s1, s2, 0.5), 0.5)

    # frame 14 (= 4*3 + 2): level 1, from kept frames 12 and 16, controls 8 and 20
    q14 = squad_by_hand(kept[8], kept[12], kept[16], kept[20])
    assert abs(abs(np.dot(q14 / np.linalg.norm(q14), rot[14, 1])) - 1) < 1e-12
    # a kept frame is its dequantised value; translations follow a cubic spline of the kept ones
    assert abs(abs(np.dot(kept[16], rot[16, 1])) - 1) < 1e-12
    from scipy.interpolate import CubicSpline

    k = seed.kept_frames(F)
    spline = CubicSpline(k, deq(clip.translations[k, 0, 0]))
    np.testing.assert_allclose(tr[:, 0, 0], spline(np.arange(F)), atol=1e-12)


@pytest.mark.parametrize(
    "path", [p for p in OWN + BVH_FILES + LAFAN_FILES + ANIMATED_ASE if frames_of(p) >= 400], ids=lambda p: p.name
)
def test_seed_ratio_is_eight_to_one(path):
    # the thesis counts the floats it compresses: the payload, without the skeleton header
    clip = load(path)
    payload, _ = seed.encode(clip)
    assert 7.2 <= metrics.size(clip, len(payload)).ratio <= 8.8


# whole files: for these short scenes the header both files share is most of the file
# (the demo phrases are capture-like; the small fixtures' synthetic swings are not)
SMALL_SCENES = DEMOS + [p for p in BVH_FILES if p.name == "bvh11_131_03.bvh"] + ANIMATED_ASE


@pytest.mark.parametrize("path", SMALL_SCENES, ids=ids(SMALL_SCENES))
def test_seam_is_three_times_smaller_than_seed_at_its_error(path):
    clip = load(path)
    seed_data = compress(clip, "seed")
    seed_err = metrics.error(clip, container.loads(seed_data).clip()).max
    seam_data = compress(clip, "seam", seed_err)
    assert len(seam_data) * 3 <= len(seed_data)


# --- the container -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_container():
    clip = load(source("fixture:bvh/sine.bvh"))
    return clip, compress(clip, "seam", 0.01)


def test_container_round_trip_is_bit_exact(small_container, tmp_path):
    clip, data = small_container
    packed = container.loads(data)
    again = container.dumps(clip, packed.codec, packed.params, packed.payload, packed.plants)
    assert again == data
    container.save(tmp_path / "x.seamz", data)
    assert (tmp_path / "x.seamz").read_bytes() == data
    a, b = container.load(tmp_path / "x.seamz").clip(), packed.clip()
    assert np.array_equal(a.rotations, b.rotations) and np.array_equal(a.translations, b.translations)
    assert a.frame_time == clip.frame_time and a.skeleton.names == clip.skeleton.names


def _as_version_3(data: bytes) -> bytes:
    """The same file as format version 3 wrote it: header and contacts zlib-compressed, the
    header without a preset dictionary (written here by hand, not by the container)."""
    _, _, hlen = container._HEAD.unpack_from(data)
    z = zlib.decompressobj(-15, container.HEADER_DICTIONARY)
    header = z.decompress(data[container._HEAD.size : container._HEAD.size + hlen])
    at = container._HEAD.size + hlen
    (plen,) = struct.unpack_from("<Q", data, at)
    at += 8 + plen
    (clen,) = struct.unpack_from("<I", data, at)
    contacts = zlib.decompressobj(-15).decompress(data[at + 4 : at + 4 + clen]) if clen else b""
    h, c = zlib.compress(header, 9), zlib.compress(contacts, 9) if clen else b""
    body = (
        container._HEAD.pack(container.MAGIC, 3, len(h))
        + h
        + data[container._HEAD.size + hlen : at]
        + struct.pack("<I", len(c))
        + c
    )
    return body + container._checksum(body)


def test_version_3_files_still_read():
    clip = load(source("demo:demo_step_touch"))
    data = compress(clip, "seam", 0.05)
    new, old = container.loads(data), container.loads(_as_version_3(data), "old.seamz")
    assert len(_as_version_3(data)) > len(data)
    assert (old.codec, old.params, old.n_frames, old.name) == (new.codec, new.params, new.n_frames, new.name)
    assert old.skeleton.names == new.skeleton.names and np.array_equal(old.skeleton.offsets, new.skeleton.offsets)
    assert [(p.joint, p.start, p.stop) for p in old.plants] == [(p.joint, p.start, p.stop) for p in new.plants]
    assert np.array_equal(old.clip().rotations, new.clip().rotations)
    # and writing it again makes the current version
    assert container.dumps(clip, old.codec, old.params, old.payload, old.plants) == data


def test_header_dictionary_is_pinned():
    # the preset dictionary is part of format version 4: a file's header inflates only
    # against the very bytes it was deflated with, so changing one needs a new version
    assert container.VERSION == 4
    assert (len(container.HEADER_DICTIONARY), zlib.crc32(container.HEADER_DICTIONARY)) == (2017, 1278155315)


def test_a_header_that_inflates_too_far_is_refused(monkeypatch):
    data = compress(load(source("demo:demo_box_turn")), "seam", 0.05)
    monkeypatch.setattr(container, "_HEADER_MOST", 1000)  # a deflate bomb, scaled down
    with pytest.raises(FormatError, match="header"):
        container.loads(data, "bomb.seamz")


def test_planted_contacts_round_trip():
    # the contacts section (byte-shuffled and deflated) gives back every contact as float32
    # holds it, and writing the file again gives the same bytes
    from core import contact, ik

    clip = load(source("demo:demo_box_turn"))
    data = compress(clip, "seam", 0.05)
    packed = container.loads(data)
    want = ik.plants(clip, contact.detect(clip))
    assert len(packed.plants) == len(want) > 20
    for p, q in zip(packed.plants, want):
        assert (p.joint, p.start, p.stop) == (q.joint, q.start, q.stop)
        np.testing.assert_array_equal(p.first, np.float32(q.first))
        np.testing.assert_array_equal(p.last, np.float32(q.last))
    assert container.dumps(clip, packed.codec, packed.params, packed.payload, packed.plants) == data
    # damage inside the section is refused, never a crash
    _, _, hlen = container._HEAD.unpack_from(data)
    end_p = container._HEAD.size + hlen + 8 + len(packed.payload)
    body = bytearray(data[:-4])
    body[end_p + 10] ^= 0xFF
    with pytest.raises(FormatError, match="planted"):
        container.loads(bytes(body) + container._checksum(bytes(body)), "bad.seamz")


@pytest.mark.parametrize(
    "damage,words",
    [
        (lambda d: b"NOTSEAMZ" + d[8:], "not a .seamz file"),
        (lambda d: d[:8] + struct.pack("<H", 99) + d[10:], "version 99"),
        (lambda d: d[: len(d) // 2], "truncated"),
        (lambda d: d[:12], "truncated"),
        (lambda d: d[:-1], "truncated"),
        (lambda d: d[:40] + bytes([d[40] ^ 1]) + d[41:], "checksum"),
        (lambda d: d + b"x", "unexpected bytes"),
        (lambda d: b"", "not a .seamz file"),
    ],
)
def test_container_refuses_damage(small_container, damage, words):
    _, data = small_container
    with pytest.raises(FormatError, match=words):
        container.loads(damage(data), "bad.seamz").clip()


def _resealed(data: bytes, payload: bytes) -> bytes:
    """The same header around another payload, with a valid checksum: what a buggy or
    hostile writer makes; the decoder must still refuse it cleanly."""
    _, _, hlen = container._HEAD.unpack_from(data)
    body = data[: container._HEAD.size + hlen] + struct.pack("<Q", len(payload)) + payload + struct.pack("<I", 0)
    return body + container._checksum(body)


def _read_or_refused(data: bytes):
    """The clip a damaged or forged file decodes to (its first frame decoded alone too), or
    None when it is refused, as it must be, with a FormatError that names the file."""
    try:
        decoded = container.loads(data, "bad.seamz")
        c = decoded.clip()
        decoded.frame(0)
    except FormatError as e:
        assert e.path == "bad.seamz"
        return None
    return c


def _header_of(data: bytes) -> dict:
    _, version, hlen = container._HEAD.unpack_from(data)
    return json.loads(
        container._inflate(
            data[container._HEAD.size : container._HEAD.size + hlen], 1 << 20, version, container.HEADER_DICTIONARY
        )
    )


def _reheaded(data: bytes, header) -> bytes:
    """The same file with another header and a valid checksum: what a hostile writer makes."""
    _, _, hlen = container._HEAD.unpack_from(data)
    h = container._deflate(json.dumps(header).encode(), container.HEADER_DICTIONARY)
    body = container._HEAD.pack(container.MAGIC, container.VERSION, len(h)) + h + data[container._HEAD.size + hlen : -4]
    return body + container._checksum(body)


def _edited(header: dict, where: tuple, value) -> dict:
    h = json.loads(json.dumps(header))
    node = h
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = value
    return h


@pytest.mark.parametrize(
    "where,value,words",
    [
        (("skeleton", "offsets", 4), float("nan"), "offset is not finite"),
        (("skeleton", "offsets", 0), float("inf"), "offset is not finite"),
        (("skeleton", "rest_rotations"), [0.0] * 16, "not a unit quaternion"),
        (("skeleton", "names", 1), 7, "name is not a string"),
        (("skeleton", "channels", 1), "Xrotation Spin Zrotation", "channels are"),
        (("skeleton", "channels", 1), "Xrotation Xrotation Zrotation", "channels are"),
        (("skeleton", "channels", 1), "Xrotation Zrotation", "0 or 3 rotation channels"),
        (("skeleton", "channels", 1), 5, "not a string"),
        (("skeleton", "parents", 1), 3, "parents first"),
        (("meters_per_unit",), 0.0, "scale"),
        (("meters_per_unit",), float("nan"), "scale"),
        (("name",), ["x"], "name"),
        (("params",), [], "codec parameters"),
        (("frames",), float("inf"), "header"),
    ],
)
def test_forged_headers_are_refused_clearly(small_container, where, value, words):
    # a header with a valid checksum but a skeleton no BVH file could have: refused when
    # read, as the BVH reader would refuse it, not left to break the editor later
    _, data = small_container
    with pytest.raises(FormatError, match=words) as e:
        container.loads(_reheaded(data, _edited(_header_of(data), where, value)), "forged.seamz")
    assert e.value.path == "forged.seamz"


def _leaves(node, where=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, where + (k,))
    elif isinstance(node, list) and node:
        for i, v in enumerate(node):
            yield from _leaves(v, where + (i,))
    yield where


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-(2**70), 2**70) | st.floats() | st.text(max_size=12),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=3),
    max_leaves=6,
)


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(data=st.data())
def test_any_forged_header_is_refused_or_makes_a_sane_clip(small_container, data, tmp_path):
    clip, good = small_container
    header = _header_of(good)
    where = data.draw(st.sampled_from([w for w in _leaves(header) if w]))
    c = _read_or_refused(_reheaded(good, _edited(header, where, data.draw(JSON_VALUES))))
    if c is None:
        return
    # what is read is a clip the rest of Seam can take: finite, and it writes as a BVH
    assert all(type(n) is str for n in c.skeleton.names) and np.isfinite(fk.positions(c)).all()
    assert isinstance(c.name, str) and c.meters_per_unit > 0
    bvh.write(c, tmp_path / "forged.bvh")


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture]
)
@given(
    flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 7)), min_size=1, max_size=6),
    cut=st.one_of(st.none(), st.integers(0, 10**6)),
)
def test_corrupted_payloads_are_refused_or_decoded_never_crash(small_container, flips, cut):
    clip, data = small_container
    packed = container.loads(data)
    payload = bytearray(packed.payload)
    for pos, bit in flips:
        payload[pos % len(payload)] ^= 1 << bit
    if cut is not None:
        payload = payload[: cut % (len(payload) + 1)]
    c = _read_or_refused(_resealed(data, bytes(payload)))
    if c is None:
        return
    assert c.rotations.shape == clip.rotations.shape
    # the Seam decoder promises finite values whatever it reads (the container relies on it)
    assert np.isfinite(c.rotations).all() and np.isfinite(c.translations).all()


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(pos=st.integers(0, 10**6), cut=st.booleans())
def test_corrupted_files_are_refused(small_container, pos, cut):
    _, data = small_container
    i = pos % len(data)
    bad = data[:i] if cut else data[:i] + bytes([data[i] ^ 0x5A]) + data[i + 1 :]
    with pytest.raises(FormatError):
        container.loads(bad, "bad.seamz").clip()


@pytest.mark.parametrize("step", [3.4028235e38, -3.4028235e38, 1e-45, 0.0])
def test_forged_steps_still_decode_to_finite_values(step):
    # the container skips its finiteness pass for the Seam decoder (Decoder.finite): even the
    # widest float32 step times the largest 32-bit integer must decode to finite numbers
    clip = load(source("fixture:bvh/orders.bvh"))  # all four track kinds
    data = compress(clip, "seam", 0.05)
    payload = bytes(container.loads(data).payload)
    head, side_head = seam._HEAD.size, seam._HEAD.size + seam._SIDE.size
    flag, stored = seam._SIDE.unpack_from(payload, head)
    side = bytearray(
        zlib.decompress(payload[side_head : side_head + stored]) if flag else payload[side_head : side_head + stored]
    )
    nt = seam._HEAD.unpack_from(payload)[2]
    side[3 * nt : 7 * nt] = np.full(nt, step, "<f4").tobytes()  # every track's step
    forged = payload[:head] + seam._SIDE.pack(0, len(side)) + bytes(side) + payload[side_head + stored :]
    decoded = container.loads(_resealed(data, forged), "forged.seamz")
    c = decoded.clip()
    assert np.isfinite(c.rotations).all() and np.isfinite(c.translations).all()
    rot, tr = decoded.frame(clip.n_frames - 1)
    assert np.isfinite(rot).all() and np.isfinite(tr).all()
