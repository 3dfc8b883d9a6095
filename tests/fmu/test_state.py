"""FMU state: get/set and serialize/deserialize round trips that continue bit-identically
(NN weights included), and refused corrupted / truncated / foreign blobs."""

import struct
import zlib

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import VERSIONS, ClosedLoop, Slave

H = 0.001


@pytest.mark.parametrize("version", VERSIONS)
def test_get_set_state_continues_bit_identically(unzipped, version):
    loop = ClosedLoop(version, unzipped)
    loop.run(499, H)  # samples k = 0..499, steps up to t_499 -> t_500 not yet taken
    x, tau, _ = loop.sample()
    loop.step(499 * H, H, tau)  # now at t_500
    c_get, c_set, c_free, _, _ = loop.c.state_api()
    p_get, p_set, p_free, _, _ = loop.p.state_api()
    cs, ps = c_get(), p_get()
    first = loop.run(300, H, k0=500)
    c_set(cs)
    p_set(ps)
    again = loop.run(300, H, k0=500)  # time was restored too: t_500 is the expected point again
    assert np.array_equal(first, again)
    assert first[-1, 8] > 0.0  # W_norm: the weights moved and were restored
    c_free(cs)
    p_free(ps)
    loop.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_serialize_roundtrip_into_new_instances(unzipped, version):
    a = ClosedLoop(version, unzipped)
    a.run(249, H)
    _, tau, _ = a.sample()
    a.step(249 * H, H, tau)
    blobs = [s.state_api()[3](s.state_api()[0]()) for s in (a.c, a.p)]
    assert all(b[:8] == b"FMIWSTAT" for b in blobs)
    ref = a.run(500, H, k0=250)
    a.free()

    # fresh instances with other parameters: the state brings everything along
    b = ClosedLoop(version, unzipped, controller_params={"Kv": 3.0}, plant_params={"m1": 5.0})
    for s, blob in zip((b.c, b.p), blobs):
        _, set_, free, _, deser = s.state_api()
        st = deser(blob)
        set_(st)
        free(st)
    again = b.run(500, H, k0=250)
    assert np.array_equal(ref, again)
    b.free()


@pytest.mark.parametrize("version", VERSIONS)
def test_state_taken_between_get_tau_and_do_step(unzipped, version):
    """A state captured after the inputs were set and tau read (before DoStep) restores the
    pending sample too."""
    loop = ClosedLoop(version, unzipped)
    loop.run(99, H)
    x, tau, _ = loop.sample()  # inputs of t_100 set, tau_100 computed
    get, set_, free, ser, deser = loop.c.state_api()
    st = deser(ser(get()))
    loop.c.set_reals(loop.c_in, [9.0, 9.0, 9.0, 9.0])  # garbage inputs
    set_(st)
    assert loop.c.get_reals(loop.c_out, 2) == tau
    free(st)
    loop.free()


def _corruptions(blob):
    yield "bit flip in payload", blob[:-12] + bytes([blob[-12] ^ 0x01]) + blob[-11:]
    yield "bit flip in header", blob[:9] + bytes([blob[9] ^ 0x80]) + blob[10:]
    yield "truncated", blob[:-5]
    yield "half", blob[: len(blob) // 2]
    yield "empty", b""
    yield "garbage", bytes(range(256)) * 2
    yield "extra byte", blob + b"\x00"
    # valid CRC but a foreign instantiation token
    n = struct.unpack_from("<I", blob, 12)[0]
    token = blob[16:16 + n]
    foreign = token[:-2] + (b"99" if token[-2:] != b"99" else b"98")
    body = blob[:16] + foreign + blob[16 + n:-4]
    yield "foreign token", body + struct.pack("<I", zlib.crc32(body))
    # valid CRC, future format version
    body = blob[:8] + struct.pack("<H", 2) + blob[10:-4]
    yield "future version", body + struct.pack("<I", zlib.crc32(body))


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["NnController", "TwoLinkArm"])
def test_corrupted_blobs_are_refused(unzipped, version, model):
    s = Slave(version, unzipped[(version, model)])
    s.init()
    get, set_, free, ser, deser = s.state_api()
    blob = ser(get())
    assert deser(blob)  # the intact one is fine
    for what, bad in _corruptions(blob):
        s.log.messages.clear()
        with pytest.raises(FMICallException):
            deser(bad)
        assert s.log.has("serialized FMU state", status=3), (what, s.log.text())
    # the other model's state is foreign
    other = "TwoLinkArm" if model == "NnController" else "NnController"
    o = Slave(version, unzipped[(version, other)], name="other")
    o.init()
    oget, _, _, oser, _ = o.state_api()
    with pytest.raises(FMICallException):
        deser(oser(oget()))
    # the other FMI version's state is foreign too
    v = 5 - version
    w = Slave(v, unzipped[(v, model)], name="w")
    w.init()
    wget, _, _, wser, _ = w.state_api()
    with pytest.raises(FMICallException):
        deser(wser(wget()))
    # and the instance still works
    s.do_step(0.0, H)
    for x in (o, w, s):
        x.free()
