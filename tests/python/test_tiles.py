"""Tile coding from Python: every case of the tiles3.py reference
(tests/data/tiles3_reference.json), integer sizes hashed as CPython
hashes tuples, the hashed coder and horde.TileCoder."""
import json

import numpy as np
import pytest

import horde
from conftest import reference_data_path


REFERENCE = reference_data_path("tiles3_reference.json")


def reference_cases():
    # The reference is part of the repository: a missing file is a failure,
    # never a reason to skip the only check against tiles3.py itself.
    assert REFERENCE.exists(), f"no tiles3 reference at {REFERENCE}"
    return {case["name"]: case for case in json.loads(REFERENCE.read_text())["cases"]}


def test_raw_coordinate_cases():
    """tiles(None, ...) and tileswrap(None, ...): evaluate each recorded call."""
    cases = [c for c in reference_cases().values() if c["call"].startswith(("tiles(None", "tileswrap(None"))]
    assert len(cases) >= 20
    for case in cases:
        got = eval(case["call"], {"tiles": horde.tiles, "tileswrap": horde.tileswrap})
        assert got == case["result"], case["name"]


def test_iht_sequences():
    cases = reference_cases()

    case = cases["manual_example_sequence_IHT1024"]
    iht = horde.IHT(1024)
    for step in case["result"]:
        assert horde.tiles(iht, 8, step["floats"]) == step["result"]
    assert iht.count() == case["iht_count_after"]

    assert horde.tiles(horde.IHT(4096), 8, [3.6, 7.21]) == cases["fresh_IHT4096_8tilings"]["result"]

    case = cases["same_IHT4096_then_ints"]
    iht = horde.IHT(4096)
    horde.tiles(iht, 8, [3.6, 7.21])
    assert horde.tiles(iht, 8, [3.6, 7.21], [1]) == case["result"]["ints_[1]"]
    assert horde.tiles(iht, 8, [3.6, 7.21], [2]) == case["result"]["ints_[2]"]
    assert horde.tiles(iht, 8, [3.6, 7.21]) == case["result"]["no_ints_again"]
    assert iht.count() == case["iht_count_after"]

    case = cases["tileswrap_IHT4096"]
    iht = horde.IHT(4096)
    assert horde.tileswrap(iht, 8, [3.6, 7.21], [10, 0]) == case["result"]["first"]
    assert horde.tileswrap(iht, 8, [13.6, 7.21], [10, 0]) == case["result"]["second_wrapped_equiv"]

    case = cases["readonly_unseen"]
    iht = horde.IHT(64)
    assert horde.tiles(iht, 4, [1.0]) == case["result"]["seen"]
    assert horde.tiles(iht, 4, [1.0], readonly=True) == case["result"]["seen"]
    assert horde.tiles(iht, 4, [5.0], readOnly=True) == case["result"]["unseen"]
    assert iht.count() == case["result"]["count"]


def test_iht_overflow_prints_once(capsys):
    case = reference_cases()["IHT_overflow_size4_8tilings"]["result"]
    iht = horde.IHT(4)
    assert horde.tiles(iht, 8, [0.0, 0.0]) == case["first"]
    assert horde.tiles(iht, 8, [0.0, 0.0]) == case["second"]
    assert iht.overfullCount == case["overfullCount"]
    assert iht.count() == case["count"] and iht.fullp() == case["fullp"]
    assert capsys.readouterr().out == case["stdout"]


def test_integer_sizes_and_a_full_table_hash_as_cpython():
    """tiles3.py indexes hash(tuple(coords)) % m for an integer m and for the
    tuples a full IHT cannot store: the same numbers come out here."""
    coords = horde.tiles(None, 8, [3.6, -7.21], [4])
    assert horde.tiles(1000003, 8, [3.6, -7.21], [4]) == [hash(tuple(c)) % 1000003 for c in coords]
    iht = horde.IHT(3)
    got = horde.tiles(iht, 8, [3.6, -7.21], [4])
    assert got[:3] == [0, 1, 2]
    assert got[3:] == [hash(tuple(c)) % 3 for c in coords[3:]]
    assert iht.getindex(tuple(coords[0])) == 0
    assert iht.getindex((99, 99), readonly=True) is None


def test_hashed_coder():
    m = 1 << 30
    floats, ints = [3.6, 7.21], [2]
    got = horde.hashed_tiles(m, 8, floats, ints)
    assert got == [horde.hash_coords(c) % m for c in horde.tiles(None, 8, floats, ints)]
    assert got == horde.hashed_tiles(m, 8, floats, ints)  # no state
    assert got != horde.hashed_tiles(m, 8, floats, ints, seed=1)
    assert all(0 <= i < m for i in got)
    wrapped = horde.hashed_tileswrap(m, 8, [13.6, 7.21], [10, 0], ints)
    assert wrapped == horde.hashed_tileswrap(m, 8, [3.6, 7.21], [10, 0], ints)


def test_tile_coder():
    coder = horde.TileCoder([{"index": 0, "min": 0, "max": 1, "tiles": 4},
                             {"index": 1, "min": -1, "max": 1, "tiles": 4, "wrap": True}],
                            num_tilings=8)
    x = coder(np.array([0.3, 0.5]))
    assert x.dtype == np.uint32 and len(x) == coder.max_active == 8
    assert len(set(x.tolist())) == 8 and all(x < coder.size)
    np.testing.assert_array_equal(coder([0.3, 0.5]), x)
    hashed = horde.TileCoder([{"min": 0, "max": 1}], num_tilings=4, backend="hashed",
                             memory_size=1 << 20, layout="independent")
    assert hashed.size == 1 << 20 and len(hashed([0.5])) == 4
    with pytest.raises(ValueError, match="memory"):
        horde.TileCoder([{"min": 0, "max": 1}], backend="hashed")
    with pytest.raises(ValueError, match="unknown key 'tile'"):
        horde.TileCoder([{"min": 0, "max": 1, "tile": 3}])
    with pytest.raises(ValueError, match="expected at least 2"):
        coder([0.5])


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"IHT size = 0 is out of range"):
        horde.IHT(0)
    with pytest.raises(ValueError, match=r"numtilings = 0 is out of range"):
        horde.tiles(horde.IHT(8), 0, [1.0])
    with pytest.raises(ValueError, match=r"floats\[1\] = nan: cannot be tiled"):
        horde.tiles(horde.IHT(8), 4, [1.0, float("nan")])
    with pytest.raises(TypeError, match="ihtORsize: expected a horde.IHT"):
        horde.tiles("iht", 4, [1.0])
    with pytest.raises(TypeError, match="floats: expected a number, got str"):
        horde.tiles(16, 4, ["a"])
    with pytest.raises(ValueError, match="wrapwidths: 2 widths for 1 floats"):
        horde.tileswrap(16, 4, [1.0], [2, 3])


def test_tile_coder_input_fields_are_checked():
    def coder(**field):
        return horde.TileCoder([dict({"min": 0, "max": 1}, **field)])
    with pytest.raises(ValueError, match=r"^inputs\[0\]\.index = -1 is out of range"):
        coder(index=-1)
    with pytest.raises(ValueError, match=r"^inputs\[0\]\.tiles = 4294967300 is out of range"):
        coder(tiles=2**32 + 4)
    with pytest.raises(ValueError, match=r"^inputs\[0\]\.tiles = 0 is out of range"):
        coder(tiles=0)
    with pytest.raises(TypeError, match=r"^inputs\[0\]\.wrap: expected a bool, got str$"):
        coder(wrap="no")
    with pytest.raises(TypeError, match=r"^inputs\[0\]\.wrap: expected a bool, got int$"):
        coder(wrap=1)
    with pytest.raises(ValueError, match=r"^inputs\[0\]\.min = nan: expected a finite number"):
        coder(min=float("nan"))
    with pytest.raises(ValueError, match=r"^num_tilings = 4294967304 is out of range"):
        horde.TileCoder([{"min": 0, "max": 1}], num_tilings=2**32 + 8)
    with pytest.raises(TypeError,
                       match=r"^inputs: expected a sequence of dicts \(one per input\), got int$"):
        horde.TileCoder(5)
    assert coder(wrap=np.True_).size == coder(wrap=True).size
    assert len(coder(wrap=False)([0.5])) == 8
    assert coder(index=2).min_inputs == 3


def test_wrap_widths_and_sequences_are_checked():
    with pytest.raises(ValueError,
                       match=r"^wrapwidths\[1\] = -3 is out of range: expected a width >= 0"):
        horde.tileswrap(16, 4, [1.0, 2.0], [0, -3])
    with pytest.raises(ValueError, match=r"^wrapwidths\[0\] = -1 is out of range"):
        horde.hashed_tileswrap(16, 4, [1.0], [-1])
    with pytest.raises(TypeError, match=r"^wrapwidths: expected a sequence of wrap widths"):
        horde.tileswrap(16, 4, [1.0], 5)
    with pytest.raises(TypeError, match=r"^ints: expected a sequence of integers, got int$"):
        horde.tiles(horde.IHT(8), 4, [1.0], ints=5)
    with pytest.raises(TypeError, match=r"^ints: expected a sequence of integers, got int$"):
        horde.hashed_tiles(16, 4, [1.0], 5)
    with pytest.raises(TypeError, match=r"^floats: expected a sequence of numbers$"):
        horde.tileswrap(16, 4, 5, [0])
    assert horde.tileswrap(16, 4, [1.0], [None]) == horde.tileswrap(16, 4, [1.0], [0])


def test_seeds_are_refused_when_negative_everywhere():
    with pytest.raises(ValueError,
                       match=r"^seed = -1 is out of range: expected an integer in \[0, 2\^64\)$"):
        horde.hashed_tiles(16, 4, [1.0], seed=-1)
    with pytest.raises(ValueError, match=r"^seed = -1 is out of range"):
        horde.hashed_tileswrap(16, 4, [1.0], [0], seed=-1)
    with pytest.raises(ValueError, match=r"^seed = -1 is out of range"):
        horde.hash_coords([1, 2], -1)
    with pytest.raises(ValueError, match=r"^hash_seed = -1 is out of range"):
        horde.TileCoder([{"min": 0, "max": 1}], backend="hashed", memory_size=64, hash_seed=-1)
    with pytest.raises(ValueError, match=r"^seed = 18446744073709551616 is out of range"):
        horde.hashed_tiles(16, 4, [1.0], seed=2**64)
    with pytest.raises(TypeError, match=r"^seed: expected an integer, got float$"):
        horde.hashed_tiles(16, 4, [1.0], seed=1.5)
    top = 2**64 - 1  # the whole unsigned range is a seed
    assert len(horde.hashed_tiles(16, 4, [1.0], seed=top)) == 4
    assert 0 <= horde.hash_coords([1, 2], top) < 2**64
    coder = horde.TileCoder([{"min": 0, "max": 1}], backend="hashed", memory_size=2**30,
                            hash_seed=top)
    assert len(coder([0.5])) == 8


def test_non_finite_floats_raise_in_tiles_and_are_missing_in_a_tile_coder():
    """docs/python.md: tiles() raises and leaves the table untouched; a
    TileCoder counts the reading in diagnostics and gives it no tiles."""
    iht = horde.IHT(64)
    with pytest.raises(ValueError, match=r"floats\[0\] = nan: cannot be tiled"):
        horde.tiles(iht, 4, [float("nan")])
    assert iht.count() == 0
    joint = horde.TileCoder([{"min": 0, "max": 1}, {"min": 0, "max": 1}], num_tilings=4)
    assert len(joint([np.nan, 0.5])) == 0 and joint.diagnostics["non_finite_inputs"] == 1
    assert len(joint([np.inf, np.nan])) == 0 and joint.diagnostics["non_finite_inputs"] == 3
    independent = horde.TileCoder([{"min": 0, "max": 1}, {"min": 0, "max": 1}], num_tilings=4,
                                  layout="independent")
    assert len(independent([np.nan, 0.5])) == 4  # the second input's tilings only
    assert independent.diagnostics["non_finite_inputs"] == 1
