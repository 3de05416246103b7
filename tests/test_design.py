import math
import re
from decimal import Decimal
from fractions import Fraction

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin import CASES, Design, InvalidDesign
from pmwm_pin.design.description import URDF_XACRO
from pmwm_pin.design.parameters import MASS_LIMIT
from pmwm_pin.validation import MAX_LENGTH


def test_cases_are_table_one():
    # Table I of the paper, in metres
    table = {"I": (0.3, 0.15, 0.6, 1.4), "II": (0.5, 0.25, 0.9, 1.7), "III": (0.5, 0.25, 1.2, 2.0)}
    for name, (r_b, r_p, l_min, l_max) in table.items():
        d = Design.case(name)
        assert (d.r_B, d.r_P, d.l_min) == (r_b, r_p, l_min)
        assert d.l_max == pytest.approx(l_max, abs=1e-12)
        assert d.stroke == pytest.approx(0.8, abs=1e-12)
        assert d.name == name
    assert Design() == Design.case("II")
    assert Design.case("ii") == Design.case("II")


def test_table_two_ranges_are_defaults():
    d = Design()
    assert d.spherical_range == pytest.approx((-math.radians(25), math.radians(25)))
    assert d.universal_range == pytest.approx((-math.radians(20), math.radians(20)))
    assert d.central_u_range == pytest.approx((-math.radians(25), math.radians(25)))
    assert d.wrist_pitch_range == pytest.approx((-math.pi / 2, math.pi / 2))
    assert (d.d4, d.d5, d.d6) == (0.10, 0.20, 0.25)
    assert d.mount_tilt == pytest.approx(math.radians(45))


@pytest.mark.parametrize(
    ("param", "value", "reason"),
    [
        ("r_B", 0.0, "positive"),
        ("r_B", -0.5, "positive"),
        ("l_min", float("nan"), "finite"),
        ("stroke", float("inf"), "finite"),
        ("d6", "abc", "number"),
        ("m_platform", -1.0, "positive"),
        ("spherical_range", (0.3, -0.3), "inverted"),
        ("universal_range", (0.2, 0.2), "empty"),
        ("central_slide_range", (0.5, float("nan")), "finite"),
        ("wrist_roll_range", (-4.0, 3.0), "within"),
        ("tool_roll_range", (1.0,), "pair"),
        ("r_P", 0.6, "smaller than r_B"),
    ],
)
def test_bad_values_are_rejected_with_the_parameter_named(param, value, reason):
    with pytest.raises(InvalidDesign) as err:
        Design.case("II", **{param: value})
    assert err.value.parameter == param
    assert reason in str(err.value)


def test_unknown_names_are_rejected():
    with pytest.raises(InvalidDesign, match="r_b.*unknown parameter"):
        Design.case("II", r_b=0.4)  # misspelt: xacro would silently ignore it
    with pytest.raises(InvalidDesign, match="strok.*unknown"):
        Design.from_mapping({"strok": 0.7})
    with pytest.raises(InvalidDesign, match="unknown"):
        Design().replace(rB=0.2)
    with pytest.raises(InvalidDesign, match="unknown design case"):
        Design.case("IV")


def test_from_mapping_accepts_xacro_spelling_of_ranges():
    d = Design.from_mapping({"r_B": 0.6, "universal_lower": -0.3, "universal_upper": 0.25})
    assert d.r_B == 0.6
    assert d.universal_range == (-0.3, 0.25)
    spelt = {k: float(v) for k, v in Design.case("III").xacro_args().items()}
    assert Design.from_mapping(spelt) == Design.case("III")


def test_replace_validates():
    d = Design().replace(stroke=0.7)
    assert d.l_max == pytest.approx(1.6)
    with pytest.raises(InvalidDesign, match="stroke"):
        Design().replace(stroke=-0.1)


def test_xacro_defaults_are_the_design_defaults():
    text = URDF_XACRO.read_text()
    defaults = dict(re.findall(r'<xacro:arg name="([^"]+)" default="([^"]+)"', text))
    for key, value in Design().xacro_args().items():
        assert float(defaults[key]) == pytest.approx(float(value), abs=1e-15), key


def test_design_is_hashable_and_frozen():
    assert hash(Design.case("I")) == hash(Design.case("I"))
    with pytest.raises(AttributeError):
        Design().r_B = 1.0  # type: ignore[misc]
    assert set(CASES) == {"I", "II", "III"}


# ---------------------------------------------------------------------------- edges
SCALARS = ("r_B", "r_P", "l_min", "stroke", "d4", "d5", "d6", "mount_tilt", "m_rod",
           "m_platform", "m_central_rod")
ANYTHING = st.one_of(
    st.booleans(), st.text(max_size=8), st.binary(max_size=8), st.none(),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**400, 10**400),
    st.decimals(allow_nan=False, allow_infinity=False, places=3).filter(lambda d: d < 10**6),
    st.fractions(max_denominator=100), st.complex_numbers(max_magnitude=10),
    st.lists(st.floats(-2, 2), max_size=3), st.tuples(st.floats(-2, 2), st.text(max_size=2)),
)


@settings(deadline=None)
@given(name=st.sampled_from(SCALARS), value=ANYTHING)
def test_edge_a_scalar_parameter_is_a_bounded_real_or_invalid_design_naming_it(name, value):
    real = (isinstance(value, int | float) and not isinstance(value, bool)
            and not isinstance(value, Decimal | Fraction))
    try:
        d = Design.case("II", **{name: value})
    except InvalidDesign as err:
        assert err.parameter in (name, "r_P")  # r_P < r_B is checked after the fields
        return
    assert real and math.isfinite(float(value))
    limit = MASS_LIMIT if name.startswith("m_") else MAX_LENGTH
    assert 0 <= getattr(d, name) <= limit


@settings(deadline=None)
@given(name=st.sampled_from(("spherical_range", "universal_range", "wrist_roll_range")),
       value=ANYTHING, side=st.sampled_from(("", "_lower", "_upper")))
def test_edge_a_range_is_a_pair_of_reals_or_invalid_design(name, value, side):
    key = name if not side else name.replace("_range", side)
    try:
        d = Design.from_mapping({key: value, **({name: value} if side else {})})
    except InvalidDesign:
        return
    lo, hi = getattr(d, name)
    assert isinstance(lo, float) and isinstance(hi, float) and lo < hi


def test_keys_must_be_names():
    for bad in ({5: 1.0}, {None: 1.0}, {("r_B",): 0.5}):
        with pytest.raises(InvalidDesign, match="names are strings"):
            Design.from_mapping(bad)
    with pytest.raises(InvalidDesign, match="expected a table"):
        Design.from_mapping([("r_B", 0.5)])


def test_every_parameter_describes_itself_and_the_flags_say_it():
    """Each Design field carries its unit and what it is; the CLI's help takes both from
    there (a gear ratio is a pure number, an acceleration limit in m/s²)."""
    from dataclasses import fields

    from pmwm_pin.cli import build_parser
    from pmwm_pin.design.parameters import Design, unit_of

    params = [f for f in fields(Design) if f.name != "name"]
    assert all(f.metadata["unit"] and f.metadata["help"] for f in params)
    assert unit_of("leg_gear_ratio") == "1" and unit_of("leg_accel_limit") == "m/s²"
    assert unit_of("central_slide_range") == "m" and unit_of("m_spindle") == "kg"
    flags = {a.option_strings[0]: a.help for a in build_parser().commands["urdf"].flags
             if a.option_strings}
    assert "[m]" not in flags["--leg-gear-ratio"] and "[m]" not in flags["--leg-efficiency"]
    assert "[m/s²]" in flags["--leg-accel-limit"] and "[rad/s²]" in flags["--wrist-accel-limit"]
    for f in params:
        assert f.metadata["help"] in flags["--" + f.name.replace("_", "-")]


def test_every_surface_of_a_parameter_derives_from_its_description():
    """Flags, help, the search space and the JSON read the fields' metadata, nothing else."""
    from dataclasses import fields

    from pmwm_pin.cli.parser import build_parser
    from pmwm_pin.design.parameters import limits_of, searchable, unit_of
    from pmwm_pin.tasks import optimize as opt

    names = [f.name for f in fields(Design) if f.name != "name"]
    flags = {a.dest: a for a in build_parser().commands["urdf"].flags
             if a.dest.startswith("design_")}
    assert sorted(flags) == sorted(f"design_{n}" for n in names)
    for n in names:
        unit = unit_of(n)
        assert (f"[{unit}]" in flags[f"design_{n}"].help) == (unit != "1"), n
    assert list(Design().as_json()) == names
    searched = searchable()
    assert opt.PARAMETERS == tuple(searched)
    assert opt.UNITS == {k: u for k, (u, _) in searched.items()}
    assert opt.DEFAULT_BOUNDS == {k: b for k, (_, b) in searched.items()}
    assert "spherical_limit" in searched and unit_of("spherical_range") == "rad"
    for n in names:  # a value beyond a parameter's limits is refused, naming it
        lo, hi = limits_of(n)
        value = (lo - 1.0, hi) if n.endswith("_range") else hi * 2 + 1
        with pytest.raises(InvalidDesign, match=rf"^design parameter {n}="):
            Design.case("II", **{n: value})
