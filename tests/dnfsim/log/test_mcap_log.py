"""The MCAP log (foxglove-sdk writer, mcap reader): byte-level and exact round trips, schemas,
crash safety (SIGKILL, Ctrl-C), bad files."""

from __future__ import annotations

import dataclasses
import hashlib
import math
import re
import struct
from pathlib import Path

import jsonschema
import numpy as np
import orjson
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

import nav
from dnfsim.log import channels as ch
from dnfsim.log import foxglove as fx
from dnfsim.log.export import DEFAULT_METRES_PER_UNIT, export_acmi, export_csv
from dnfsim.log.proc import open_log
from dnfsim.log.reader import LogError, load_channels, load_run
from dnfsim.log.writer import RunLog
from fdm_bridge import load_profile
from fdm_bridge.flight import fly
from fdm_bridge.frames import GeoReference, ned_to_geodetic

pytestmark = pytest.mark.jsbsim  # flies JSBSim (`make test-fast` leaves it out)

REPO = Path(__file__).resolve().parents[3]
PAPER = REPO / "scenarios" / "paper.toml"
ARRAYS = [f.name for f in dataclasses.fields(nav.KinematicResult) if f.type == "np.ndarray"]
# A long run that does not arrive: slow k_u, long duration.
SLOW = {"control": {"k_u_speed_one_unit_behind": 1e-6}, "simulation": {"duration": 10000.0}}


def logged_run(path: Path, scenario: nav.Scenario, **kwargs) -> nav.KinematicResult:
    with RunLog(path, scenario, parameters={"test": True}, **kwargs) as log:
        result = nav.simulate(scenario, observer=log.kinematic_observer())
        log.end("kinematic", result.status, result.detail)
        log.finish(result.summary())
    return result


@pytest.fixture(scope="module")
def paper_log(tmp_path_factory) -> tuple[Path, nav.KinematicResult]:
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    return path, logged_run(path, nav.load_scenario(PAPER))


def assert_same_arrays(a: nav.KinematicResult, b: nav.KinematicResult, rows: int | None = None):
    for name in ARRAYS:
        x, y = getattr(a, name)[:rows], getattr(b, name)[:rows]
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert np.array_equal(x, y), name


def test_round_trip_is_exact(paper_log):
    path, live = paper_log
    run = load_run(path)
    assert run.complete
    assert run.scenario == live.scenario
    rebuilt = run.results["kinematic"]
    assert (rebuilt.status, rebuilt.detail) == (live.status, live.detail)
    assert_same_arrays(rebuilt, live)
    assert rebuilt.summary() == live.summary() == run.summary
    assert run.metadata["dnfsim.versions"]["numpy"] == np.__version__
    assert run.parameters["test"] is True
    assert run.start_time_ns > 1_500_000_000 * 10**9


def test_load_channels_columns(paper_log):
    path, live = paper_log
    cols = load_channels(path)
    assert np.array_equal(cols["/kinematic/state"]["t"], live.t)
    assert np.array_equal(cols["/kinematic/state"]["phi1"], live.state[:, 3])
    assert np.array_equal(cols["/kinematic/command"]["V"], live.v)
    assert cols["/kinematic/clearance"]["obstacles"].shape == live.clearance_obstacles.shape
    tf = cols["/tf"]
    body = tf["child_frame_id"] == "kinematic_body"
    assert np.array_equal(tf["translation.x"][body], live.state[:, 0])


def test_messages_validate_against_schemas(paper_log):
    path, _ = paper_log
    seen = validate_log(path)
    assert {"/scene", "/tf", "/events", *ch.KINEMATIC.topics} <= seen


def validate_log(path: Path) -> set[str]:
    """Validate every message of a log against its schema (Foxglove's published ones for
    the well-known types: the repository's copies); returns the topics seen."""
    own = {c.schema_name: c.schema() for m in ch.MODELS.values() for c in m.channels}
    validators: dict[str, jsonschema.Validator] = {}
    seen: set[str] = set()
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            if schema.name not in validators:
                if schema.name.startswith("foxglove."):
                    reference = (fx.SCHEMA_DIR / f"{schema.name[9:]}.json").read_bytes()
                    assert schema.data == reference, schema.name
                    schema_dict = orjson.loads(reference)
                else:
                    schema_dict = own[schema.name]
                    assert orjson.loads(schema.data) == schema_dict
                cls = jsonschema.validators.validator_for(schema_dict)
                validators[schema.name] = cls(schema_dict)
            validators[schema.name].validate(orjson.loads(message.data))
            seen.add(channel.topic)
    return seen


def test_schema_copies_are_foxglove_published_ones():
    """The repository's Foxglove schemas are the unmodified files its README lists."""
    readme = (fx.SCHEMA_DIR / "README.md").read_text()
    listed = dict(
        (name, digest)
        for digest, name in re.findall(r"^([0-9a-f]{64})  (\S+\.json)$", readme, re.M)
    )
    files = {p.name for p in fx.SCHEMA_DIR.glob("*.json")}
    assert files == set(listed) == {f"{n[9:]}.json" for n in (fx.SCENE_UPDATE, fx.FRAME_TRANSFORM,
                                                              fx.LOCATION_FIX, fx.LOG)}  # fmt: skip
    for name, digest in listed.items():
        assert hashlib.sha256((fx.SCHEMA_DIR / name).read_bytes()).hexdigest() == digest, name


# --- byte-level round trip: the JSON read back is the JSON the run's data encodes to --------


def file_messages(path: Path) -> dict[str, list[tuple[int, bytes]]]:
    """``{topic: [(log time, data), ...]}`` in file order, read with the mcap library."""
    out: dict[str, list[tuple[int, bytes]]] = {}
    with path.open("rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            assert message.publish_time == message.log_time
            out.setdefault(channel.topic, []).append((message.log_time, message.data))
    return out


def row_of(result, spec: ch.ModelSpec, i: int) -> dict:
    """Sample ``i`` of a result as the sample row the writer got (plain floats; a float32
    array as the shortest decimals of its values)."""
    attrs = {f.attr for c in spec.channels for f in c.fields}
    attrs |= {spec.pose.position[0], spec.pose.attitude[0]}
    if spec.pose.geodetic:
        attrs.add(spec.pose.geodetic[0])
    out = {}
    for a in attrs:
        values = np.asarray(getattr(result, a))
        if values.dtype == np.float32:
            values = ch.shortest_decimals(values)
            assert np.array_equal(values.astype(np.float32), getattr(result, a), equal_nan=True)
        out[a] = np.asarray(values, dtype=float)[i].tolist()
    return out


def expected_model_messages(result, spec: ch.ModelSpec, start_ns: int, scale: float):
    """What the writer must have logged for every sample of ``result``: the bytes of each
    model channel, of the body frame on /tf and of /<model>/location."""
    out: dict[str, list[tuple[int, bytes]]] = {}
    dumps = orjson.dumps
    for i, t in enumerate(result.t.tolist()):
        ns = start_ns + round(t * 1e9)
        row = row_of(result, spec, i)
        for topic, data in ch.messages_for_sample(spec, t, row):
            out.setdefault(topic, []).append((ns, data))
        (pa, pc), (aa, ac) = spec.pose.position, spec.pose.attitude
        pos, att = row[pa], row[aa]
        point = (pos[pc] * scale, pos[pc + 1] * scale, pos[pc + 2] * scale)
        q = fx.quaternion_from_euler(att[ac], att[ac + 1], att[ac + 2])
        tf = fx.frame_transform(ns, fx.NED_FRAME, spec.body_frame, point, q)
        out.setdefault("tf", []).append((ns, dumps(tf)))
        if spec.pose.geodetic:
            ga, gc = spec.pose.geodetic
            g = row[ga]
            fix = fx.location_fix(ns, spec.body_frame, math.degrees(g[gc]), math.degrees(g[gc + 1]),
                                  g[gc + 2])  # fmt: skip
            out.setdefault(f"/{spec.name}/location", []).append((ns, dumps(fix)))
    return out


def assert_model_bytes(got: dict, result, spec: ch.ModelSpec, start_ns: int, scale: float) -> None:
    expected = expected_model_messages(result, spec, start_ns, scale)
    body = [(ns, d) for ns, d in got["/tf"] if orjson.loads(d)["child_frame_id"] == spec.body_frame]
    assert body == expected.pop("tf")
    for topic, messages in expected.items():
        assert got[topic] == messages, topic


def test_every_channel_round_trips_byte_for_byte_in_process(paper_log):
    path, live = paper_log
    got = file_messages(path)
    start_ns = load_run(path).start_time_ns
    assert_model_bytes(got, live, ch.KINEMATIC, start_ns, 1.0)
    scene = got["/scene"]
    workspace = orjson.dumps(fx.scene_update(fx.workspace_entities(start_ns, live.scenario)))
    assert scene[0] == (start_ns, workspace)
    # the path segments of the scene join up to the logged positions
    points = []
    for _, data in scene:
        for entity in orjson.loads(data)["entities"]:
            if entity["id"].startswith("kinematic/path/"):
                segment = [(p["x"], p["y"], p["z"]) for p in entity["lines"][0]["points"]]
                points += segment if not points else segment[1:]
    assert points == [tuple(p) for p in live.state[:, :3].tolist()]
    world = [d for _, d in got["/tf"] if orjson.loads(d)["child_frame_id"] == fx.NED_FRAME]
    assert world[0] == orjson.dumps(fx.world_from_ned(start_ns))
    ((ns, event),) = got["/events"]
    assert orjson.loads(event)["message"] == f"kinematic: {live.status} ({live.detail})"


@pytest.fixture(scope="module")
def short_flight(tmp_path_factory):
    """A 20 s c172p flight with its twin, logged as ``dnfsim run`` logs (writer process)."""
    path = tmp_path_factory.mktemp("flight") / "run.mcap"
    scenario = nav.load_scenario(PAPER).with_overrides(flight={"duration": 20.0})
    profile = load_profile("c172p")
    mpu = profile.metres_per_unit
    params = {"aircraft": "c172p", "metres_per_unit": mpu}
    with open_log(path, scenario, parameters=params,
                  aircraft_profile=profile.source.read_text()) as log:  # fmt: skip
        kin = nav.simulate(scenario, observer=log.kinematic_observer())
        log.end("kinematic", kin.status, kin.detail)
        flight = fly(scenario, profile, observer=log.flight_observer(mpu))
        log.end("jsbsim", flight.status, flight.detail)
        log.finish({"status": flight.status, "detail": flight.detail})
    return path, kin, flight


def test_every_channel_round_trips_byte_for_byte_from_the_writer_process(short_flight):
    path, kin, flight = short_flight
    got = file_messages(path)
    start_ns = load_run(path).start_time_ns
    assert_model_bytes(got, kin, ch.KINEMATIC, start_ns, 1.0)
    assert_model_bytes(got, flight, ch.JSBSIM, start_ns, 1.0 / flight.metres_per_unit)
    assert {"/scene", "/tf", "/events", *ch.KINEMATIC.topics, *ch.JSBSIM.topics,
            "/jsbsim/location"} == set(got)  # fmt: skip
    validate_log(path)


def test_the_twin_of_a_flight_is_a_ghost(short_flight):
    path, _, _ = short_flight
    vehicles = {}
    for _, data in file_messages(path)["/scene"]:
        for entity in orjson.loads(data)["entities"]:
            if entity["id"].endswith("/vehicle"):
                vehicles[entity["id"]] = entity["spheres"][0]["color"]["a"]
    assert vehicles == {"kinematic_body/vehicle": 0.35, "aircraft_body/vehicle": 1.0}


def test_frames_and_quaternions():
    # world (ENU) <- ned: north maps to +y, east to +x, down to -z.
    x, y, z, w = fx.WORLD_FROM_NED
    rot = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    assert np.allclose(rot @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(rot @ [0, 1, 0], [1, 0, 0])
    assert np.allclose(rot @ [0, 0, 1], [0, 0, -1])
    # body x axis of the quaternion = J_I of eq. (2)
    qx, qy, qz, qw = fx.quaternion_from_euler(0.3, 0.4, 1.1)
    nose = [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qz * qw), 2 * (qx * qz - qy * qw)]
    assert np.allclose(nose, nav.body_axis(0.4, 1.1))


def test_decimation_keeps_last_sample(tmp_path):
    path = tmp_path / "run.mcap"
    live = logged_run(path, nav.load_scenario(PAPER), decimation=7)
    rebuilt = load_run(path).results["kinematic"]
    keep = np.unique(np.r_[np.arange(0, live.t.size, 7), live.t.size - 1])
    assert np.array_equal(rebuilt.t, live.t[keep])
    assert np.array_equal(rebuilt.state, live.state[keep])


def test_exports(paper_log, tmp_path):
    path, live = paper_log
    files = {p.name: p for p in export_csv(path, tmp_path / "csv")}
    rows = files["kinematic_state.csv"].read_text().splitlines()
    assert rows[0] == "t [s],x [units],y [units],z [units],phi1 [rad],phi2 [rad],phi3 [rad]"
    assert len(rows) == live.t.size + 1
    assert float(rows[-1].split(",")[4]) == live.state[-1, 3]
    acmi = export_acmi(path, tmp_path / "run.acmi").read_text().splitlines()
    assert acmi[:2] == ["FileType=text/acmi/tacview", "FileVersion=2.1"]
    assert acmi[2].startswith("0,ReferenceTime=")
    assert sum(line.startswith("1,T=") for line in acmi) == live.t.size
    # the obstacles, the start and the target: static objects in the first frame, placed as
    # the kinematic vehicle is (its first sample is the start)
    first = acmi.index("#0.000")
    statics = {line.split(",", 1)[0]: line for line in acmi[first + 1 :] if "Static" in line}
    ws = live.scenario.workspace
    assert set(statics) == {f"{0x100 + j:x}" for j in range(len(ws.obstacles))} | {"fe", "ff"}
    vehicle = next(line for line in acmi if line.startswith("1,T="))
    start_lon_lat_alt = statics["ff"].split("T=")[1].split(",")[0]
    assert vehicle.split("T=")[1].startswith(start_lon_lat_alt.rsplit("|", 1)[0])
    mpu = DEFAULT_METRES_PER_UNIT
    ref = GeoReference(h_m=ws.radius * mpu)
    for j, obstacle in enumerate(ws.obstacles):
        lat, lon, alt = ned_to_geodetic(np.array(obstacle.center_ned) * mpu, ref)
        fields = dict(kv.split("=", 1) for kv in statics[f"{0x100 + j:x}"].split(",")[1:])
        assert [float(v) for v in fields["T"].split("|")] == pytest.approx(
            [math.degrees(lon), math.degrees(lat), alt], abs=1e-6
        )
        assert float(fields["Radius"]) == pytest.approx(obstacle.radius * mpu, abs=0.01)
    assert "Name=target" in statics["fe"]


# --- bad input --------------------------------------------------------------------------


def one_line_error(path: Path) -> str:
    with pytest.raises(LogError) as info:
        load_run(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message
    return message


def test_foreign_mcap(tmp_path):
    path = tmp_path / "foreign.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="someone-else")
        schema = writer.register_schema("x", "jsonschema", b"{}")
        channel = writer.register_channel("/x", "json", schema)
        writer.add_message(channel, 10**18, b"{}", 10**18)
        writer.finish()
    assert "not a dnfsim log" in one_line_error(path)
    with pytest.raises(LogError):
        load_channels(path)


def test_garbage_empty_truncated_missing(paper_log, tmp_path):
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"PK\x03\x04 this is a zip file, not MCAP" * 10)
    assert "not an MCAP file" in one_line_error(garbage)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    assert "empty file" in one_line_error(empty)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(paper_log[0].read_bytes()[:40])
    assert "truncated" in one_line_error(cut)
    assert "cannot read" in one_line_error(tmp_path / "missing.mcap")


def test_a_chunk_whose_length_is_not_written_yet_ends_the_read(paper_log, tmp_path):
    """A log read while it is written may end in a chunk header whose data length is still
    2**64 - 1: the read stops there, as at any truncation (the run killed mid-chunk)."""
    data = paper_log[0].read_bytes()
    pos, chunks = 8, []
    while pos < len(data) - 8:  # the records, between the magic bytes at both ends
        opcode, length = struct.unpack_from("<BQ", data, pos)
        if opcode == 0x06:
            chunks.append(pos)
        pos += 9 + length
    head = data[: chunks[len(chunks) // 2]]  # the first half of the chunks
    body = struct.pack("<QQQI", 0, 0, 0, 0) + struct.pack("<I", 4) + b"zstd" + b"\xff" * 8
    cut = tmp_path / "being-written.mcap"
    cut.write_bytes(head + struct.pack("<BQ", 0x06, len(body)) + body)
    whole, part = load_channels(paper_log[0]), load_channels(cut)
    topic = "/kinematic/state"
    assert 0 < len(part[topic]["t"]) < len(whole[topic]["t"])
    assert np.array_equal(part[topic]["t"], whole[topic]["t"][: len(part[topic]["t"])])


def test_foxglove_layout_paths_exist():
    """Every plotted path of docs/foxglove-layout.json is a logged field, every panel is in
    the layout, and the map follows a LocationFix topic."""
    layout = orjson.loads((REPO / "docs" / "foxglove-layout.json").read_bytes())
    fields = {
        c.topic: {"t", *(f.key for f in c.fields)} for m in ch.MODELS.values() for c in m.channels
    }
    arrays = {c.topic: {f.key for f in c.fields if f.is_array} for m in ch.MODELS.values()
              for c in m.channels}  # fmt: skip
    config = layout["configById"]
    paths = [p["value"] for cfg in config.values() for p in cfg.get("paths", [])]
    assert paths
    for path in paths:
        topic, key = path.split(".", 1)
        key, index = re.fullmatch(r"(\w+)(\[\d+\])?", key).groups()
        assert key in fields[topic], path
        assert (index is not None) == (key in arrays[topic]), path
    assert {"/jsbsim/reference.gamma_clipped", "/jsbsim/clearance.boundary"} <= set(paths)

    def panels(node) -> set[str]:
        return {node} if isinstance(node, str) else panels(node["first"]) | panels(node["second"])

    assert panels(layout["layout"]) == set(config)
    (map_panel,) = (cfg for name, cfg in config.items() if name.startswith("map!"))
    assert map_panel["followTopic"] == "/jsbsim/location"


def test_float32_values_are_written_as_their_shortest_decimals():
    kept = np.array([[0.3, np.nan], [-1.0e-8, 3.4e38], [1.5707964, 0.0]], dtype=np.float32)
    decimals = ch.shortest_decimals(kept)
    assert decimals.dtype == np.float64 and decimals.shape == kept.shape
    assert np.array_equal(decimals.astype(np.float32), kept, equal_nan=True)  # nothing lost
    assert orjson.dumps(decimals.tolist()) == b"[[0.3,null],[-1e-8,3.4e+38],[1.5707964,0.0]]"
    assert orjson.dumps(kept.astype(float).tolist()).startswith(b"[[0.30000001192092896,")
    assert ch.shortest_decimals(np.empty((0, 4), dtype=np.float32)).shape == (0, 4)
