"""arso.Setup: the set-up file's keys, round trip, and errors naming file, key path and unit."""

from __future__ import annotations

import pathlib

import pytest

from arso.models import MassSpringChain
from arso.setup_file import LogColumn, LogFormat, Setup

EXAMPLE = """\
sample_time = 0.001            # s
[actuator]
mass = 0.059                   # kg (nominal, data sheet)
force_constant = 6.43          # N/A
[chain]
masses = [0.019, 0.019, 0.019] # kg
stiffness = [300.0, 300.0, 300.0]
damping = [0.1, 0.1, 0.1]
ground_stiffness = 0.0         # optional
ground_damping = 0.0           # optional
[sensors]
encoder_resolution = 1e-6      # m
current_noise = 0.005          # A rms, optional
max_current = 5.0              # A, optional: becomes the runtime's Bounds
encoder_range = [-0.1, 0.1]    # m, optional: becomes the runtime's Bounds
[observers]
dob_bandwidth = 628.0          # rad/s
rfob_bandwidth = 628.0
dob_order = 2
[log]                          # optional: how to read the user's files
t = { column = "time", scale = 1.0 }
x_a = { column = "enc", scale = 1e-6 }   # e.g. encoder in um
i_a = { column = "iq_ref", scale = 1e-3 } # e.g. current in mA
current_shift = 0              # samples, if the logger writes i_a late
"""


def _write(tmp_path: pathlib.Path, text: str) -> pathlib.Path:
    p = tmp_path / "rig.toml"
    p.write_text(text)
    return p


def test_example_file_reads_every_key(tmp_path: pathlib.Path) -> None:
    s = Setup.load(_write(tmp_path, EXAMPLE))
    assert s.sample_time == 0.001
    assert s.chain == MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    assert (s.encoder_resolution, s.current_noise, s.max_current) == (1e-6, 0.005, 5.0)
    assert s.position_bounds == (-0.1, 0.1) and s.current_bounds == (-5.0, 5.0)
    assert (s.dob.mass, s.dob.force_constant, s.dob.bandwidth, s.dob.order) == (0.059, 6.43, 628.0, 2)
    assert s.rfob.bandwidth == 628.0
    assert (s.noise.encoder_resolution, s.noise.current_noise) == (1e-6, 0.005)
    assert s.log == LogFormat(LogColumn("time", 1.0), LogColumn("enc", 1e-6), LogColumn("iq_ref", 1e-3), 0)


def test_save_load_round_trip_keeps_the_comment(tmp_path: pathlib.Path) -> None:
    s = Setup.load(_write(tmp_path, EXAMPLE))
    s2 = Setup(s.sample_time, s.chain, s.encoder_resolution, s.current_noise, s.max_current, s.encoder_range,
               500.0, 400.0, 3, s.log, comment="identified from log.csv\nsecond line")
    out = s2.save(tmp_path / "out.toml")
    assert out.read_text().startswith("# identified from log.csv\n# second line\n")
    back = Setup.load(out)
    assert back == s2 and back.comment == s2.comment
    assert (back.dob_bandwidth, back.rfob_bandwidth, back.dob_order) == (500.0, 400.0, 3)


def test_optional_sections_default(tmp_path: pathlib.Path) -> None:
    text = "sample_time = 0.0005\n[actuator]\nmass = 0.1\nforce_constant = 2\n[chain]\nmasses = [0.02]\n" \
           "stiffness = [100]\ndamping = [0]\n[sensors]\nencoder_resolution = 5e-7\n"
    s = Setup.load(_write(tmp_path, text))
    assert s.log.is_default and s.current_noise is None and s.current_bounds is None and s.dob_bandwidth == 628.0
    assert "[log]" not in s.save(tmp_path / "o.toml").read_text()


@pytest.mark.parametrize(("old", "new", "expected"), [
    ("mass = 0.059 ", "", "missing key 'actuator.mass' (a number in kg)"),
    ("masses = [0.019, 0.019, 0.019]", "masses = [0.019, -0.019, 0.019]", "'chain.masses[1]' must be a positive number in kg"),
    ("sample_time = 0.001", "sample_time = 1", "milliseconds typed as seconds"),
    ("sample_time = 0.001", "sample_time = \"1ms\"", "'sample_time' must be a positive number in s"),
    ("stiffness = [300.0, 300.0, 300.0]", "stiffness = [300.0, 300.0]", "'chain.stiffness' must have 3 entries"),
    ("stiffness = [300.0, 300.0, 300.0]", "stiffness = [0.0, 300.0, 300.0]", "'chain.stiffness[0]' must be a positive"),
    ("encoder_resolution = 1e-6", "encoder_resolution = 0", "'sensors.encoder_resolution' must be a positive number in m"),
    ("encoder_resolution = 1e-6", "encoder_resolution = 1", "micrometres typed as metres"),
    ("encoder_range = [-0.1, 0.1]", "encoder_range = [0.1, -0.1]", "'sensors.encoder_range' must be [min, max] in m"),
    ("dob_order = 2", "dob_order = 4", "'observers.dob_order' must be 2 or 3"),
    ("current_shift = 0 ", "current_shift = -1 ", "'log.current_shift' must be a whole number of samples"),
    ("x_a = { column = \"enc\", scale = 1e-6 }", "x_a = { column = \"enc\", scale = 0 }", "'log.x_a.scale' must be a non-zero number in m per file unit (negative flips the sign)"),
    ("t = { column = \"time\", scale = 1.0 }", "t = { column = \"time\", scale = -1.0 }", "'log.t.scale' must be a positive number in s per file unit"),
    ("dob_order = 2", "dob_order = 2\nbandwith = 3", "unknown key 'observers.bandwith'"),
    ("[sensors]", "[sensor]", "unknown key 'sensor'"),
])
def test_errors_name_file_key_and_unit(tmp_path: pathlib.Path, old: str, new: str, expected: str) -> None:
    assert old in EXAMPLE
    path = _write(tmp_path, EXAMPLE.replace(old, new))
    with pytest.raises(ValueError) as info:
        Setup.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and expected in message and "\n" not in message


def test_invalid_toml_names_the_file(tmp_path: pathlib.Path) -> None:
    path = _write(tmp_path, "sample_time = = 1\n")
    with pytest.raises(ValueError, match=f"{path}: not valid TOML"):
        Setup.load(path)


def test_constructor_validates() -> None:
    chain = MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1])
    with pytest.raises(ValueError, match="sample_time must be in s"):
        Setup(0.5, chain, 1e-6)
    with pytest.raises(ValueError, match="encoder_resolution must be a positive number in m"):
        Setup(0.001, chain, -1e-6)
    with pytest.raises(ValueError, match="micrometres typed as metres"):
        Setup(0.001, chain, 1.0)
    with pytest.raises(ValueError, match="dob_order must be 2 or 3"):
        Setup(0.001, chain, 1e-6, dob_order=1)


EXTRA = EXAMPLE + 'laser3 = { column = "L3", scale = 1e-6 }  # an extra column, logged in um\nref = "R"\n'


def test_extra_log_columns_are_read_and_round_trip(tmp_path: pathlib.Path) -> None:
    s = Setup.load(_write(tmp_path, EXTRA))
    assert dict(s.log.columns) == {"laser3": LogColumn("L3", 1e-6), "ref": LogColumn("R", 1.0)}
    assert (s.log.t, s.log.x_a, s.log.current_shift) == (LogColumn("time", 1.0), LogColumn("enc", 1e-6), 0)
    out = s.save(tmp_path / "out.toml")
    assert '[log.laser3]\ncolumn = "L3"\nscale = 1e-06\n' in out.read_text()
    back = Setup.load(out)
    assert back == s and dict(back.log.columns) == dict(s.log.columns)
    assert hash(back) == hash(s)  # a frozen set-up stays hashable with extra columns
    # Extra columns alone make the section worth writing.
    only = Setup(s.sample_time, s.chain, s.encoder_resolution, log=LogFormat(columns={"laser3": LogColumn("L3", 1e-6)}))
    assert not only.log.is_default and Setup.load(only.save(tmp_path / "only.toml")) == only


@pytest.mark.parametrize(("line", "expected"), [
    ('laser3 = { column = "L3", scale = 0.0 }', "'log.laser3.scale' must be a non-zero number in SI unit per file unit"),
    ("laser3 = 5", "'log.laser3' must be { column = \"NAME\", scale = FACTOR } (an extra column"),
    ('laser3 = { column = "" }', "'log.laser3' must be { column"),
    ('laser3 = { column = "L3", unit = "um" }', "unknown key 'log.laser3.unit' (expected column, scale)"),
    ('laser3 = { column = "enc", scale = 1e-6 }', "'log.laser3' reads column 'enc', which 'log.x_a' already reads"),
])
def test_extra_log_column_errors_name_file_key_and_unit(tmp_path: pathlib.Path, line: str, expected: str) -> None:
    path = _write(tmp_path, EXAMPLE + line + "\n")
    with pytest.raises(ValueError) as info:
        Setup.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and expected in message and "\n" not in message


def test_log_format_constructor_validates() -> None:
    with pytest.raises(ValueError, match="an extra column needs a name other than t, x_a, i_a, current_shift"):
        LogFormat(columns={"x_a": LogColumn("enc2")})
    with pytest.raises(ValueError, match=r"columns\['laser'\] reads column 't', which t already reads"):
        LogFormat(columns={"laser": LogColumn("t")})
    with pytest.raises(ValueError, match="three different columns"):
        LogFormat(x_a=LogColumn("t"))
    with pytest.raises(ValueError, match="scale must be a non-zero number in SI unit per file unit"):
        LogColumn("L3", 0.0)
    with pytest.raises(ValueError, match="t.scale must be a positive number in s"):
        LogFormat(t=LogColumn("t", -1.0))
    assert LogColumn("enc", -1e-6).scale == -1e-6  # an encoder counting the other way round
    with pytest.raises(ValueError, match="current_shift must be a whole number of samples"):
        LogFormat(current_shift=-1)
    fmt = LogFormat(columns={"laser": LogColumn("L")})
    with pytest.raises(TypeError):
        fmt.columns["other"] = LogColumn("O")  # type: ignore[index]
