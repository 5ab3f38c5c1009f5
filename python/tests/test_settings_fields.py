"""The Python attributes of the described Settings structs against their field
descriptors (flexinv/settings.hpp, exposed as S.fields()): every descriptor is
an attribute holding the C++ default, a value just outside each end of its
range is refused by S.validate() (the C++ check, flexinv.InvalidArgument
naming the key) and one just inside is not refused as out of range; and the
apps' `--schema` tables, when the apps are built, hold the same defaults."""

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import flexinv
from conftest import ROOT

STRUCTS = ["MinTimeSettings", "ExtremaSettings", "FftSettings", "IlcSettings", "RegulationSettings"]
MAX = sys.float_info.max
INT_MAX = 2**31 - 1


def probes(f):
    """(inside, outside) values at each finite end of the field's range."""
    inside, outside = [], []
    integer = f["kind"] == "integer"
    if f["lo"] != -MAX:
        if integer:
            lo = math.floor(f["lo"]) + 1 if f["lo_open"] else math.ceil(f["lo"])
            inside.append(lo)
            if lo - 1 >= -(2**31):
                outside.append(lo - 1)
        else:
            inside.append(math.nextafter(f["lo"], MAX) if f["lo_open"] else f["lo"])
            outside.append(f["lo"] if f["lo_open"] else math.nextafter(f["lo"], -MAX))
    if f["hi"] != MAX:
        if integer:
            hi = math.ceil(f["hi"]) - 1 if f["hi_open"] else math.floor(f["hi"])
            inside.append(hi)
            if hi + 1 <= INT_MAX:
                outside.append(hi + 1)
        else:
            inside.append(math.nextafter(f["hi"], -MAX) if f["hi_open"] else f["hi"])
            outside.append(f["hi"] if f["hi_open"] else math.nextafter(f["hi"], MAX))
    return inside, outside


@pytest.mark.parametrize("name", STRUCTS)
def test_attributes_follow_the_descriptors(name):
    cls = getattr(flexinv, name)
    fields = cls.fields()
    assert fields, name
    cls().validate()  # the defaults are valid
    for f in fields:
        key = f["key"]
        assert getattr(cls(), key) == f["default"], (name, key)
        assert f["doc"] in getattr(cls, key).__doc__, (name, key)
        if f["kind"] not in ("integer", "number"):
            continue
        inside, outside = probes(f)
        for v in outside:
            s = cls()
            setattr(s, key, v)
            with pytest.raises(flexinv.InvalidArgument, match=f"{name}.{key} = "):
                s.validate()
        for v in inside:
            s = cls()
            setattr(s, key, v)
            try:
                s.validate()
            except flexinv.InvalidArgument as e:  # a relation (tau_initial <= tau_cap), never the range:
                others = [o["key"] for o in fields if o["key"] != key]  # the message names the other field
                assert any(f"{name}.{o}" in str(e) for o in others), (name, key, v, str(e))


def test_the_apps_schema_tables_hold_the_descriptors_defaults():
    build = Path(os.environ.get("FLEXINV_BUILD_DIR", ROOT / "build" / "release"))
    exe = build / "apps" / "flexinv-optimal-inversion"
    if not exe.exists():
        pytest.skip(f"{exe} not built")
    table = subprocess.run([str(exe), "--schema"], capture_output=True, text=True, check=True).stdout
    for f in flexinv.MinTimeSettings.fields():
        if f["kind"] == "choice":
            continue
        row = next(line for line in table.splitlines() if line.startswith(f"| `search.{f['key']}` |"))
        default = row.split(" | ")[3].strip("`")
        expected = str(f["default"]).lower() if f["kind"] == "boolean" else f["default"]
        if f["kind"] == "number":
            assert float(default) == expected, (f["key"], row)
        else:
            assert default == str(expected), (f["key"], row)
