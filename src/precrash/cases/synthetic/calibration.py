"""Every number of the synthetic case set, in one place.

``docs/synthetic-cases.md`` gives the public source of each value or says that it is an
assumption. The values describe how junction crashes happen (who turns, how fast people drive
and ride, how they accelerate, brake and steer, the road surface, the view).

The *free* assumptions (crash-type and variant shares, who yields, behaviour and reaction
shares, obstruction shares, bicycle shares, friction bands within the road-surface classes)
are not set here by hand: they are read from ``precrash/data/synthetic_calibration.json``,
which ``precrash cases calibrate`` writes (:mod:`.calibrate`): the values that bring the
paper's two published cause figures out of this population, each within its documented
plausible range. Everything else here is fixed.

Shares are probabilities that sum to 1 within a dict; ranges are ``(low, high)`` of a uniform
distribution; ``Normal`` is a normal distribution truncated to ``[low, high]``. Speeds are in
km/h where the name says so, everything else in SI units.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources

from ...systems.components import CALIBRATION_FILE
from .population import Population


def load_calibration() -> dict:
    """The shipped calibration record: ``population`` (free tables), ``evade_lat_accel_mps2``
    and the record of the search."""
    return json.loads(resources.files("precrash").joinpath(CALIBRATION_FILE).read_text(encoding="utf-8"))


_CALIBRATED = load_calibration()
_FREE_SHARES = _CALIBRATED["population"]["shares"]
_FREE_CHANCES = _CALIBRATED["population"]["chances"]
#: Lateral acceleration of the TTE evasive manoeuvre that the calibration chose [m/s^2] (the
#: one model parameter the paper leaves unstated): the model's default of
#: ``evasion.lat_accel_mps2`` (:mod:`precrash.systems.components` reads it from the same record).
EVADE_LAT_ACCEL_MPS2 = float(_CALIBRATED["evade_lat_accel_mps2"])


@dataclass(frozen=True)
class Normal:
    """Normal distribution truncated (by resampling) to [low, high]."""

    mean: float
    sd: float
    low: float
    high: float


# -- where: area and junction layout ----------------------------------------------------------
#: Destatis 2018: 69.0 % of injury crashes inside built-up areas, 24.3 % on rural roads (without
#: motorways, where there are no junctions of this kind) -> 74 : 26.
AREA_SHARES = {"urban": 0.74, "rural": 0.26}
#: Angle between the two roads [deg]: around 90, skewed junctions in both directions (assumption).
JUNCTION_ANGLE_DEG = Normal(90.0, 12.0, 60.0, 120.0)
#: Lane width by area [m] (German design guidelines RASt 06 / RAL 2012, typical range).
LANE_WIDTH_M = {"urban": (2.75, 3.5), "rural": (3.0, 3.5)}
#: Stop or give-way line: distance of a waiting vehicle's front before the crossing carriageway [m].
STOP_LINE_GAP_M = (0.5, 3.0)
#: A turner waiting inside the junction for a gap stands this far before the conflict [m].
WAITING_GAP_M = (2.0, 7.0)

# -- who: opponents -----------------------------------------------------------------------------
#: Share of bicycles among the opponents, by area (assumption; bicycles are frequent in urban
#: junction crashes with cars and rarer on rural roads).
BICYCLE_SHARE = {"urban": _FREE_CHANCES["bicycle:urban"], "rural": _FREE_CHANCES["bicycle:rural"]}
#: Share of pedelecs among bicycles (assumption).
PEDELEC_SHARE = 0.30
#: Passenger car footprint [m] (typical of the German fleet: VW Polo 4.07 x 1.75, VW Golf
#: 4.28 x 1.79, VW Passat 4.77 x 1.83) and wheelbase as a share of the length.
CAR_LENGTH_M = Normal(4.40, 0.35, 3.60, 5.20)
CAR_WIDTH_M = Normal(1.80, 0.06, 1.65, 1.95)
CAR_WHEELBASE_SHARE = (0.58, 0.63)
#: Bicycle with rider [m]: Euro NCAP / ISO 19206-4 bicyclist target about 1.8 m long; rider's
#: shoulders and handlebar 0.55 to 0.70 m wide.
BICYCLE_LENGTH_M = (1.65, 1.95)
BICYCLE_WIDTH_M = (0.55, 0.70)

#: Where cyclists ride (assumption): on the carriageway, their centre this far inside its right
#: edge, or on a cycle lane or path, their centre this far beyond the edge [m]; a cyclist going
#: the same way as a car that turns right is on a cycle lane or on a path whose crossing is
#: set back from the junction.
CYCLIST_ON_CARRIAGEWAY_SHARE = 0.5
CYCLIST_EDGE_DISTANCE_M = 0.6
CYCLIST_PATH_OFFSET_M = (0.8, 2.5)
SAME_DIRECTION_CYCLIST_OFFSET_M = (1.5, 5.0)

# -- what: crash types and their variants --------------------------------------------------------
#: Crash types: German accident types 3 (turning into / crossing, "Einbiegen/Kreuzen") and 2
#: (turning off, "Abbiegen"); type 3 is the most frequent type of urban injury crash
#: (Destatis 2018: 25.6 %). The split is an assumption.
CRASH_TYPE_SHARES = _FREE_SHARES["crash_type"]
#: Variants (who turns where) by crash type and opponent kind (assumption). Names:
#:   crossing           both go straight across the junction
#:   ego_left_oncoming  ego turns left across an oncoming opponent going straight
#:   opp_left_across    the oncoming opponent turns left across the ego's path
#:   ego_right_cyclist  ego turns right across a cyclist going straight on its right
#:   ego_right_into     ego turns right out of a side road into the path of an opponent from the left
#:   ego_left_into      ego turns left out of a side road across the path of an opponent from the left
#:   opp_left_into      the opponent from the right turns left out of a side road across the ego's lane
#: In a left turn across the path, the straight-going vehicle's front usually hits the turning
#: one's side; a turning ego hits an oncoming car's side only when it has turned far enough, so
#: an oncoming car opponent of a turning ego drives in the through lane beside a left-turn
#: pocket (where a queue may stand), an oncoming cyclist on its cycle lane or path.
#: Turning into the lane of a vehicle that comes from the other side (ego turning left into the
#: far lane, opponent turning right or left into the ego's lane) is a merge: the contact is a
#: side-swipe or the opponent's front, not the paper's front-to-side, so it is left out.
VARIANT_SHARES = {
    ("straight_crossing", "car"): {"crossing": 1.0},
    ("straight_crossing", "bicycle"): {"crossing": 1.0},
    **{(crash_type, kind): _FREE_SHARES[f"variant:{crash_type}:{kind}"]
       for crash_type in ("turn_across_path", "turn_into_path") for kind in ("car", "bicycle")},
}
#: Side the opponent comes from where the variant leaves it open (assumption: even).
OPP_FROM_RIGHT_SHARE = 0.5
#: Who must yield in a straight crossing: the ego in this share of cases (assumption; in GIDAS
#: the participant numbered 1, the default ego, is the main causer).
EGO_YIELDS_SHARE = _FREE_CHANCES["ego_yields"]

# -- how fast --------------------------------------------------------------------------------------
#: Car travel speeds [km/h] by area: urban streets with 30 and 50 km/h limits, rural roads with
#: 100 km/h and slower junction approaches, and rural junctions with a 70 km/h limit (the usual
#: speed limit at accident-prone rural junctions, StVO sign 274; assumption, consistent with the
#: limits of the StVO).
CAR_SPEED_KMH = {
    "urban": {"limit_30": Normal(32.0, 6.0, 18.0, 48.0), "limit_50": Normal(47.0, 7.0, 28.0, 66.0)},
    "rural": {"limit_70": Normal(60.0, 9.0, 40.0, 85.0), "limit_100": Normal(72.0, 12.0, 45.0, 100.0)},
}
#: Which speed regime a car drives in (calibrated: the shares of 30 km/h streets among the urban
#: junctions, and of 70 km/h junctions among the rural ones, in the paper's crashes are unpublished).
CAR_SPEED_SHARES = {"urban": _FREE_SHARES["car_speed:urban"], "rural": _FREE_SHARES["car_speed:rural"]}
#: Bicycle travel speeds [km/h]: naturalistic data give about 19 km/h for free-riding cyclists
#: and about 22 km/h for pedelecs (UDV 2014/2015; Schleinitz et al. 2017: pedelecs ~2 km/h faster).
BICYCLE_SPEED_KMH = {"conventional": Normal(17.0, 4.0, 8.0, 28.0), "pedelec": Normal(20.0, 4.0, 10.0, 30.0)}
#: Speeds in a turn [km/h] (assumption).
TURN_SPEED_KMH = {("car", "left"): (15.0, 30.0), ("car", "right"): (10.0, 20.0),
                  ("bicycle", "left"): (8.0, 16.0), ("bicycle", "right"): (8.0, 15.0)}
#: Path radius of the centre in a turn [m] and the clothoids' share of the heading change.
TURN_RADIUS_M = {("car", "left"): (6.0, 12.0), ("car", "right"): (5.0, 9.0),
                 ("bicycle", "left"): (4.0, 8.0), ("bicycle", "right"): (3.0, 6.0)}
CLOTHOID_FRACTION = (0.2, 0.45)
#: A yielding car driver who does not stop slows to this share of the travel speed (assumption).
NO_STOP_SPEED_SHARE = (0.5, 1.0)

# -- how they move: behaviours -----------------------------------------------------------------
#: Yielding car drivers at a stop or give-way line. NHTSA (1994, unsignalized straight crossing
#: path crashes): drivers ran the stop sign in about 42 %; the others stopped, then proceeded.
#: The split of the latter into full stops and rolling starts is an assumption.
YIELD_BEHAVIOUR_CAR = _FREE_SHARES["behaviour:yield_car"]
#: Yielding cyclists rarely stop fully (assumption).
YIELD_BEHAVIOUR_BICYCLE = _FREE_SHARES["behaviour:yield_bicycle"]
#: Turners: waiting for a gap in the junction (turning across) or at the line (turning into).
TURN_ACROSS_BEHAVIOUR = _FREE_SHARES["behaviour:turn_across"]
TURN_INTO_BEHAVIOUR = _FREE_SHARES["behaviour:turn_into"]
#: Participants with the right of way (assumption).
PRIORITY_BEHAVIOUR = _FREE_SHARES["behaviour:priority"]
#: The ego's own behaviour tables (calibrated): the ego is the car whose front strikes the
#: other's side, which selects how a yielding or turning ego moves (docs/synthetic-cases.md).
EGO_BEHAVIOUR = {name: _FREE_SHARES[f"behaviour:ego_{name}"] for name in ("yield_car", "turn_across", "turn_into", "priority")}
#: Accelerating from the line [m/s^2]: drivers in intersection crashes accelerate harder than
#: typical drivers (Scanlon et al. 2018, EDR data); cyclists gently (assumption).
PULL_OUT_ACCEL = {"car": (1.0, 3.0), "bicycle": (0.5, 1.5)}
ROLLING_SPEED_MPS = {"car": (1.0, 3.0), "bicycle": (1.0, 2.5)}
WAIT_S = (0.5, 4.0)
APPROACH_DECEL = {"car": (1.0, 3.0), "bicycle": (0.5, 1.5)}
#: Speeding up / slowing down on the approach: rate [m/s^2] and duration [s] (assumption).
SPEED_CHANGE_ACCEL = {"car": (0.5, 2.0), "bicycle": (0.2, 0.8)}
SPEED_CHANGE_S = (1.5, 4.0)
TURN_ACCEL = (0.0, 1.0)
TURN_S = (1.0, 2.5)
#: Late reactions. Share of drivers and riders who brake before the impact (most drivers in
#: crashes fail to act: Kaplan & Prato 2012; shares are an assumption), brake onset before the
#: impact (SHRP 2: median TTC at the precipitating event 1.35 to 1.44 s, Galloway et al. 2023;
#: minus a reaction time), and deceleration.
BRAKE_SHARE = {who: _FREE_CHANCES[f"brakes:{who}"] for who in ("priority", "yielding", "bicycle")}
BRAKE_ONSET_S = (0.2, 1.2)
BRAKE_DECEL = {"car": (4.0, 9.0), "bicycle": (2.0, 4.5)}
#: Evasive steering within the last second (opponent and ego, when not turning; assumption):
#: share, heading change [deg], duration of the manoeuvre [s].
STEER_SHARE = {who: _FREE_CHANCES[f"steers:{who}"] for who in ("opponent", "ego")}
STEER_HEADING_DEG = {"opponent": (5.0, 25.0), "ego": (3.0, 15.0)}
#: The heading change split at the Steering cause's 10 deg: a gentle correction or a strong
#: swerve; how the swerves divide between the two is calibrated (``steer_angle:<who>``).
STEER_HEADING_BANDS_DEG = {who: {"gentle": (low, 10.0), "strong": (10.0, high)} for who, (low, high) in STEER_HEADING_DEG.items()}
STEER_S = (0.5, 1.2)
#: Braking and traction are limited by the road: at most these shares of mu g [-].
BRAKE_FRICTION_SHARE = 0.95
TRACTION_FRICTION_SHARE = 0.8

# -- the road surface -----------------------------------------------------------------------------
#: Destatis 2015, injury crashes by road condition: dry 227,186; wet, damp or slippery 72,184;
#: wintry 6,289 -> 74.3 / 23.6 / 2.1 %. Wintry split into snow and ice (assumption).
FRICTION_CLASS_SHARES = {"dry": 0.743, "wet": 0.236, "snow": 0.013, "ice": 0.008}
#: Tyre-road friction [-] by class: dry 0.7 to 1.0 (dry asphalt 0.7 to 0.8, dry concrete 0.8 to
#: 0.9, more on good surfaces with modern tyres; Euro NCAP test surfaces have a peak braking
#: coefficient of 0.9), wet 0.45 to 0.75, packed snow 0.25 to 0.35, ice bounded
#: below by 0.18, the minimum of the paper's GIDAS set.
FRICTION_RANGE = {"dry": (0.70, 1.00), "wet": (0.45, 0.75), "snow": (0.25, 0.35), "ice": (0.18, 0.25)}
#: Bands within the dry and wet classes [-]: the calibration sets how a class's cases divide
#: between its bands (the class ranges and the class shares stay those above); snow and ice
#: have one band each. Dry: worn asphalt 0.70 to 0.80 and concrete 0.80 to 0.92 (tyre-road
#: table), good surfaces with modern tyres from 0.92 up, where mu g reaches the AEB's 9 m/s^2.
FRICTION_BANDS = {
    "dry": {"low": (0.70, 0.80), "mid": (0.80, 0.92), "high": (0.92, 1.00)},
    "wet": {"low": (0.45, 0.60), "high": (0.60, 0.75)},
    "snow": {"all": (0.25, 0.35)},
    "ice": {"all": (0.18, 0.25)},
}
FRICTION_BAND_SHARES = {"dry": _FREE_SHARES["friction_band:dry"], "wet": _FREE_SHARES["friction_band:wet"],
                        "snow": {"all": 1.0}, "ice": {"all": 1.0}}

# -- the view -------------------------------------------------------------------------------------
#: Share of cases with a view obstruction, where the variant allows one (assumption), and the
#: kinds by area. Corner obstructions stand between the ego's approach and the opponent's; a
#: queued vehicle stands in the oncoming lane of an ego turning left.
OBSTRUCTION_SHARE = {site: {area: _FREE_CHANCES[f"obstructed:{site}:{area}"] for area in ("urban", "rural")}
                     for site in ("corner", "oncoming")}
CORNER_OBSTRUCTION_KINDS = {"urban": {"building": 0.5, "parked_vehicle": 0.3, "hedge": 0.2},
                            "rural": {"hedge": 0.6, "building": 0.2, "parked_vehicle": 0.2}}
#: Building: set back from both road edges [m], length along each road [m].
BUILDING_SETBACK_M = (1.5, 6.0)
BUILDING_SIZE_M = (15.0, 40.0)
#: Hedge around the corner: setback [m], thickness [m], length of each arm [m].
HEDGE_SETBACK_M = (0.5, 2.5)
HEDGE_THICKNESS_M = (0.6, 1.5)
HEDGE_ARM_M = (8.0, 25.0)
#: Parked vehicles at the kerb: how many, distance of the first from the corner [m] (parking is
#: banned within 5 m of a junction, StVO section 12, and often done anyway), gap [m], size [m].
PARKED_COUNT = (1, 3)
PARKED_FROM_CORNER_M = (0.0, 12.0)
PARKED_GAP_M = (0.5, 1.5)
PARKED_SIZES_M = ((4.4, 1.8), (4.8, 1.85), (5.5, 2.0))
#: Queue in the oncoming turning lane: how many vehicles, distance of the first one's front
#: from the junction [m].
QUEUE_COUNT = (1, 3)
QUEUE_FROM_JUNCTION_M = (0.5, 3.0)
#: An obstruction counts only if it hides the opponent from the 1R/1V sensor, while inside its
#: cone, for at least this long [s].
MIN_HIDDEN_S = 0.3

# -- the recording and the weights ---------------------------------------------------------------
#: Length of the recording before the first contact [s] (assumption).
RECORDING_S = (5.0, 8.0)
#: Sample interval of the stored recording [s] and the span before the contact sampled at the
#: simulation step (so that the step before the contact is a stored sample, not interpolated).
RECORD_STEP_S = 0.1
DENSE_SPAN_S = 0.3
#: Crashes per year in Germany that the whole set represents: the paper's 925 simulated cases
#: stand for about 9,600 injury crashes a year (its front-to-side crashes with a passenger-car
#: ego and a car or bicycle opponent, about 45,000 a year, after its further filters).
POPULATION_PER_YEAR = 9_600.0
#: Where on the ego's front (lateral offset, share of its width) and on the opponent's side
#: (share of its length from its front) the nominal impact point lies. The opponent's side is
#: split into a front, middle and rear third of the range; how the impacts divide between them
#: is calibrated (``impact_point:<kind>``), uniform within a third.
IMPACT_LATERAL_SHARE = (-0.35, 0.35)
IMPACT_FRACTION = {"car": (0.15, 0.85), "bicycle": (0.25, 0.75)}
IMPACT_FRACTION_BANDS = {
    kind: {"front": (low, low + (high - low) / 3.0), "middle": (low + (high - low) / 3.0, low + 2.0 * (high - low) / 3.0),
           "rear": (low + 2.0 * (high - low) / 3.0, high)}
    for kind, (low, high) in IMPACT_FRACTION.items()
}


# -- the decision tables of a stratum ----------------------------------------------------------
def population(free: dict | None = None) -> Population:
    """The decision tables of :func:`~.scenario.draw_stratum`: the fixed shares of this module
    and the free ones of ``free`` (``{"shares": ..., "chances": ...}``; default: the shipped
    calibration)."""
    free = free or _CALIBRATED["population"]
    shares = {
        "area": AREA_SHARES,
        "friction_class": FRICTION_CLASS_SHARES,
        "friction_band:snow": {"all": 1.0},
        "friction_band:ice": {"all": 1.0},
        "obstruction_kind:urban": CORNER_OBSTRUCTION_KINDS["urban"],
        "obstruction_kind:rural": CORNER_OBSTRUCTION_KINDS["rural"],
        "variant:straight_crossing:car": {"crossing": 1.0},
        "variant:straight_crossing:bicycle": {"crossing": 1.0},
        **free["shares"],
    }
    chances = {"pedelec": PEDELEC_SHARE, "opp_from_right": OPP_FROM_RIGHT_SHARE, **free["chances"]}
    return Population(shares, chances)


#: The population of the shipped calibration.
POPULATION = population()
