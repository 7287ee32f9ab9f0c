"""OpenSCENARIO reader fixes (issue 15) and hardening (issue 18), each on a small file written for it."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import precrash
from precrash.cases.openscenario import read_openscenario
from precrash.errors import InputError
from test_openscenario import crossing, follow, polyline, scenario, simple_crossing, vehicle, write

TWO = f'<ScenarioObject name="Ego">{vehicle("car1")}</ScenarioObject><ScenarioObject name="Target">{vehicle("bike", "bicycle", 0.6, 1.8, 0.6)}</ScenarioObject>'


def declarations(**values):
    inner = "".join(f'<ParameterDeclaration name="{k}" parameterType="double" value="{v}"/>' for k, v in values.items())
    return f"<ParameterDeclarations>{inner}</ParameterDeclarations>"


def test_parameters_declared_at_story_and_maneuver_level(tmp_path):
    ego, opp = crossing()
    plain = read_openscenario(write(tmp_path, scenario(TWO, follow("Ego", polyline(ego)) + follow("Target", polyline(opp))), "plain.xosc"))[0][0]
    ego_text = polyline(ego).replace('x="-32.0"', 'x="${$StoryShift - 32.0}"', 1)
    opp_text = polyline(opp).replace(f'h="{math.pi / 2!r}"', 'h="$TargetHeading"')
    groups = follow("Ego", ego_text) + follow("Target", opp_text).replace('<Maneuver name="m">', '<Maneuver name="m">' + declarations(TargetHeading=math.pi / 2), 1)
    text = scenario(TWO, groups).replace('<Story name="s">', '<Story name="s">' + declarations(StoryShift=0.5), 1)
    [case], _ = read_openscenario(write(tmp_path, text))
    assert case.ego.trajectory.x[0] == pytest.approx(plain.ego.trajectory.x[0] + 0.5)
    np.testing.assert_array_equal(case.ego.trajectory.x[1:], plain.ego.trajectory.x[1:])
    np.testing.assert_allclose(case.opponent.trajectory.psi, math.pi / 2)
    # a Maneuver's declarations are its own: another maneuver does not see them
    leaked = scenario(TWO, follow("Ego", polyline(ego).replace('x="-32.0"', 'x="$TargetHeading"', 1)) + groups.split("</ManeuverGroup>", 1)[1])
    with pytest.raises(InputError, match=r"undeclared parameter \$TargetHeading"):
        read_openscenario(write(tmp_path, leaked, "leaked.xosc"))


@pytest.mark.parametrize(
    "expression, value",
    [("${PI / 2}", math.pi / 2), ("${pi * 0.5}", math.pi / 2), ("${true * PI / 2}", math.pi / 2), ("${(not false) * PI / 2}", math.pi / 2),
     ("${E - E + PI / 2}", math.pi / 2), ("${(true and false) + (true or false) * PI / 2}", math.pi / 2)],
)
def test_the_built_in_constants_of_expressions(tmp_path, expression, value):
    ego, opp = crossing()
    opp_text = polyline(opp).replace(f'h="{math.pi / 2!r}"', f'h="{expression}"')
    [case], _ = read_openscenario(write(tmp_path, scenario(TWO, follow("Ego", polyline(ego)) + follow("Target", opp_text))))
    np.testing.assert_allclose(case.opponent.trajectory.psi, value)


def test_a_participant_standing_still_keeps_its_last_heading(tmp_path):
    """Without h, the heading comes from the path; while standing (with 0.1 mm of noise) it is held."""
    ego, opp = crossing(n=31)
    rng = np.random.default_rng(1)
    # the ego drives in at 45 degrees, brakes at 4 m/s^2 to a stop at 2 s and stands with noise
    angle = math.radians(45.0)
    travelled = lambda t: 8.0 * min(t, 2.0) - 2.0 * min(t, 2.0) ** 2  # noqa: E731
    moving = [(t, -10.0 + travelled(t) * math.cos(angle), -10.0 + travelled(t) * math.sin(angle), 0.0) for t, *_ in ego if t < 1.95]
    standing = [(t, -10.0 + 8.0 * math.cos(angle) + rng.normal(0, 1e-4), -10.0 + 8.0 * math.sin(angle) + rng.normal(0, 1e-4), 0.0)
                for t, *_ in ego if t >= 1.95]
    path = write(tmp_path, scenario(TWO, follow("Ego", polyline(moving + standing, h=False)) + follow("Target", polyline(opp))))
    [case], _ = read_openscenario(path)
    psi = case.ego.trajectory.psi
    np.testing.assert_allclose(psi[: len(moving) - 1], angle, atol=1e-9)
    np.testing.assert_allclose(psi[len(moving):], psi[len(moving) - 1], atol=0)  # held, no jumps
    assert case.ego.trajectory.v.min() > -0.05  # no longer "negative speed"
    cases = precrash.load_cases(str(path))
    assert len(cases) == 1 and not cases.rejected


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda t: t.replace('<WorldPosition x="-32.0" y="0.0" h="0.0"/>', '<LanePosition roadId="1" laneId="-1" s="0"/>', 1),
         "vertex position is LanePosition; only WorldPosition is supported: positions on a road network need its OpenDRIVE road"),
        (lambda t: t.replace('<WorldPosition x="-32.0" y="0.0" h="0.0"/>', '<RoadPosition roadId="1" s="0" t="0"/>', 1), "play the scenario in esmini and read its log: `--via esmini`"),
        (lambda t: t.split("<ParameterDeclarations>")[0] + '<ParameterValueDistribution><ScenarioFile filepath="cut-in.xosc"/>'
         '<Deterministic/></ParameterValueDistribution></OpenSCENARIO>', "an OpenSCENARIO parameter-distribution file: it describes variations of the scenario it names (cut-in.xosc)"),
        (lambda t: '<?xml version="1.0"?><commonRoad commonRoadVersion="2020a" benchmarkID="ZAM_1"><dynamicObstacle id="1"/></commonRoad>',
         "a CommonRoad scenario, which precrash does not read"),
    ],
    ids=["lane-position", "road-position", "parameter-distribution", "commonroad"],
)
def test_what_is_not_supported_says_why_and_what_to_do(tmp_path, change, message):
    path = write(tmp_path, change(simple_crossing(tmp_path).read_text()), "bad.xosc")
    with pytest.raises(InputError) as error:
        read_openscenario(path)
    assert str(error.value).startswith(f"file {path}") and message in str(error.value)


def test_a_commonroad_xml_file_given_as_a_source_is_named(tmp_path):
    path = write(tmp_path, '<?xml version="1.0"?><commonRoad commonRoadVersion="2020a"/>', "ZAM_Tjunction-1_1_T-1.xml")
    with pytest.raises(InputError, match="CommonRoad scenario, which precrash does not read: write the trajectories"):
        precrash.load_cases(str(path))


def test_a_dynamic_openpass_profile_says_why_it_cannot_be_read(tmp_path):
    import shutil

    from pcm_helpers import OPENPASS

    folder = tmp_path / "1000232"
    shutil.copytree(OPENPASS, folder)
    profiles = folder / "ProfilesCatalog.xml"
    profiles.write_text(profiles.read_text().replace('<AgentProfile Name="Agent_1" Type="Static">', '<AgentProfile Name="Agent_1" Type="Dynamic">'))
    with pytest.raises(InputError, match="agent profile 'Agent_1' is Dynamic: openPASS draws its vehicle at random"):
        precrash.load_cases(str(folder))


# -- hardening (issue 18): one line naming the file, in bounded time and memory -------------------
def _vertex_times(tmp_path, times):
    ego, opp = crossing(n=len(times))
    ego = [(t, *rest) for t, (_, *rest) in zip(times, ego)]
    opp = [(t, *rest) for t, (_, *rest) in zip(times, opp)]
    return write(tmp_path, scenario(TWO, follow("Ego", polyline(ego)) + follow("Target", polyline(opp))))


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: write(p, simple_crossing(p).read_text().replace('encoding="UTF-8"', 'encoding="klingon-8"'), "enc.xosc"), "unknown encoding"),
        (lambda p: _vertex_times(p, [0.0, 1e9, 2e9]), "vertex time 1e+09 s is beyond 1e+06 s"),
        (lambda p: _vertex_times(p, [0.0, 1e300, 2e300]), "vertex time 1e+300 s is beyond"),
        (lambda p: _vertex_times(p, [0.0, 1e-12, 0.1, 0.2]), "time steps by less than 1e-06 s"),
        (lambda p: _vertex_times(p, [0.0, 5e5, 1e6]), "the trajectory lasts 1e+06 s (more than 600 s)"),
        (lambda p: write(p, simple_crossing(p).read_text().replace('x="-32.0"', 'x="${' + "+".join(["1"] * 100_000) + '}"', 1), "long.xosc"),
         "an expression of 199,999 characters"),
        (lambda p: write(p, simple_crossing(p).read_text().replace('x="-32.0"', 'x="${' + "(" * 900 + "1" + ")" * 900 + '}"', 1), "deep.xosc"),
         "cannot read the expression"),
        (lambda p: write(p, simple_crossing(p).read_text().replace('description="test"', 'description="' + "a" * (17 * 1024**2) + '"'), "big.xosc"),
         "attribute description of <FileHeader> has 17,825,792 characters"),
        (lambda p: write(p, simple_crossing(p).read_text().replace("<RoadNetwork/>", "<a>" * 200 + "</a>" * 200 + "<RoadNetwork/>"), "nest.xosc"),
         "elements nest more than 100 levels deep"),
        (lambda p: write(p, simple_crossing(p).read_text().replace('x="-32.0"', 'x="1e8"', 1), "far.xosc"), "position 1e+08 m is beyond 1e+07 m"),
        (lambda p: write(p, simple_crossing(p).read_text().replace('length="4.5"', 'length="1e300"', 1), "size.xosc"), "BoundingBox length 1e+300 m is not a footprint size"),
        (lambda p: write(p, simple_crossing(p).read_text().replace('x="-32.0"', 'x="${10 ** 400}"', 1), "pow.xosc"), "cannot evaluate"),
    ],
    ids=["encoding", "time-1e9", "time-1e300", "near-equal-times", "1e6-s", "100k-terms", "nested-parentheses", "17-MB-attribute", "depth", "coordinate",
         "size", "overflow"],
)
def test_hostile_files_give_one_line_naming_the_file_quickly(tmp_path, make, message):
    path = make(tmp_path)
    start = time.perf_counter()
    with pytest.raises(InputError) as error:
        read_openscenario(path)
    assert time.perf_counter() - start < 10.0
    text = str(error.value)
    assert "\n" not in text and text.startswith(f"file {path}") and message in text, text
