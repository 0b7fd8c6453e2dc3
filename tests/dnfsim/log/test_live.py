"""The live view: ``dnfsim run --live`` serves the run over Foxglove's WebSocket protocol (real
server, real client with the ``websockets`` package, real subprocesses), paced, with the
kinematic twin in step, a late client still served after the end, Ctrl-C finishing the file;
and the pacing queue itself."""

from __future__ import annotations

import collections
import json
import math
import os
import queue
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import orjson
import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect

import nav
from dnfsim.log import live as lv
from dnfsim.log.reader import LogError, load_channels, load_run
from dnfsim.log.writer import RunLog, log_channels
from tests.conftest import ROOT, SCENARIOS

CLOSE_S = 1.0  # the client's closing handshake (Client.__enter__)
WAIT_S = 120.0  # upper bound of every wait below (a loaded machine); the runs take seconds
# the c172p flying the paper's scenario for a long time: still going when the test is done
LONG_FLIGHT = (
    SCENARIOS / "paper.toml"
).read_text() + "\n[flight]\nduration = 30000.0\ncapture_radius = 0.001\n"


def start(tmp_path: Path, *args: str) -> tuple[subprocess.Popen, str]:
    """``dnfsim ARGS --port 0 --out tmp_path`` in a new session; returns it and the URL it
    prints. Its stdout lines are collected by a thread (:func:`wait_for_line`)."""
    cmd = [sys.executable, "-m", "dnfsim.cli", *args, "--port", "0", "--out", str(tmp_path)]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in proc.stdout], daemon=True).start()
    proc.lines = lines  # type: ignore[attr-defined]
    found = re.search(r"ws://127\.0\.0\.1:\d+", wait_for_line(proc, "live view on ws://"))
    assert found
    return proc, found.group(0)


def wait_for_line(proc: subprocess.Popen, text: str) -> str:
    """The next line of the run's stdout holding ``text`` (fails after WAIT_S)."""
    deadline = time.monotonic() + WAIT_S
    while (left := deadline - time.monotonic()) > 0:
        try:
            line = proc.lines.get(timeout=left)  # type: ignore[attr-defined]
        except queue.Empty:
            break
        if text in line:
            return line
    stop(proc)
    raise AssertionError(f"no line with {text!r} printed: {proc.stderr.read()}")


def stop(proc: subprocess.Popen, sig: int = signal.SIGINT) -> int:
    """Send ``sig`` to the run (as Ctrl-C in its terminal: the whole group); its exit code."""
    if proc.poll() is None:
        os.killpg(proc.pid, sig)
    try:
        return proc.wait(timeout=WAIT_S)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=WAIT_S)


class Client:
    """A Foxglove WebSocket client (subprotocol ``foxglove.sdk.v1``) subscribing to every
    channel advertised; records ``(topic, log time ns, data)`` of each message."""

    def __init__(self, url: str):
        self.url = url
        self.topics: dict[int, str] = {}  # subscription id -> topic
        self.messages: list[tuple[str, int, bytes]] = []
        self.counts: collections.Counter[str] = collections.Counter()  # messages per topic
        self.first_advertised: set[str] | None = None  # the topics of the first advertisement

    def receive_until(self, done, seconds: float = WAIT_S) -> None:
        """Receive until ``done(self)``; fails after ``seconds``."""
        deadline = time.monotonic() + seconds
        while not done(self):
            assert time.monotonic() < deadline, f"timed out; topics {sorted(self.advertised)}"
            try:
                frame = self.ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                # a subscription the server refuses (level 2: error) would leave its topic
                # silent and the wait running out: fail with the server's reason instead
                assert msg["op"] != "status" or msg["level"] < 2, msg["message"]
                if msg["op"] == "advertise":
                    if self.first_advertised is None:
                        self.first_advertised = {c["topic"] for c in msg["channels"]}
                    subs = []
                    for channel in msg["channels"]:
                        sid = len(self.topics) + 1
                        self.topics[sid] = channel["topic"]
                        subs.append({"id": sid, "channelId": channel["id"]})
                    self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
            else:  # message data: opcode 1, subscription id, log time, payload
                opcode, sid, log_time = struct.unpack_from("<BIQ", frame)
                assert opcode == 1
                self.messages.append((self.topics[sid], log_time, frame[13:]))
                self.counts[self.topics[sid]] += 1

    @property
    def advertised(self) -> set[str]:
        return set(self.topics.values())

    def on(self, topic: str) -> list[tuple[int, bytes]]:
        return [(ns, data) for t, ns, data in self.messages if t == topic]

    def __enter__(self) -> Client:
        # no keepalive pings: a client behind a 20x-paced stream on a loaded machine queues
        # the server's pong behind its backlog and closed itself after 20 s (1011) in a CI
        # run; the test's own WAIT_S bounds every wait instead. The closing handshake waits
        # at most CLOSE_S: websockets' 10 s default was a third of a test whose client never
        # reads (its close frame queues behind what it left unread; the run is gone by then)
        self._connection = connect(self.url, subprotocols=["foxglove.sdk.v1"],
                                   open_timeout=WAIT_S, ping_interval=None,
                                   close_timeout=CLOSE_S)  # fmt: skip
        self.ws = self._connection.__enter__()
        return self

    def __exit__(self, *exc) -> None:
        self._connection.__exit__(*exc)


@pytest.mark.jsbsim  # flies the c172p (`make test-fast` leaves it out)
@pytest.mark.serial  # a 20x-paced stream: the client must keep up (a core of its own)
def test_live_run_streams_the_flight_and_its_twin_and_ctrl_c_finishes_the_file(tmp_path):
    scenario = tmp_path.parent / f"{tmp_path.name}-long.toml"  # not in the output folder
    scenario.write_text(LONG_FLIGHT)
    proc, url = start(tmp_path, "run", str(scenario), "--live", "--speed", "20")
    try:
        with Client(url) as client:
            # counted as they come (the done check runs after every frame: scanning all the
            # messages each time let a client on a loaded machine fall behind the stream)
            client.receive_until(lambda c: c.counts["/jsbsim/state"] >= 50)
            # Ctrl-C with the client connected and reading on, as Foxglove does: it gets a
            # close frame (the server sends it after what is queued for the client; a client
            # that stopped reading meanwhile filled its socket, and the run's exit, which
            # waits 10 s for its log writer, cut the connection first: 1006 in a CI run)
            os.killpg(proc.pid, signal.SIGINT)
            with pytest.raises(ConnectionClosed) as closed:
                while True:
                    client.ws.recv(timeout=WAIT_S)
            assert closed.value.rcvd is not None, "dropped without a close frame (1006)"
        code = proc.wait(timeout=WAIT_S)  # no second Ctrl-C: the run is writing summary.json
    finally:
        stop(proc)  # a no-op once it has exited
    assert code == 130
    assert "Traceback" not in proc.stderr.read()
    # as a plain run cut by Ctrl-C: summary.json, regenerated from the log
    summary = orjson.loads((tmp_path / "summary.json").read_bytes())
    assert summary["jsbsim"]["status"] == "interrupted"
    expected = {"/kinematic/state", "/scene", "/tf", *(f"/jsbsim/{name}" for name in (
        "state", "command", "reference", "clearance", "location"))}  # fmt: skip
    assert expected <= client.advertised
    # every channel of the run was there when the client connected (made before the flight:
    # dnfsim.log.writer.log_channels), the twin's and the flight's alike
    assert expected | {"/events", "/jsbsim/sensed"} <= client.first_advertised
    # the twin, simulated before the flight, streams in step with it: its samples do not
    # all come first
    order = [t for t, _, _ in client.messages if t in ("/kinematic/state", "/jsbsim/state")]
    assert "/kinematic/state" in order[order.index("/jsbsim/state") :]
    # what the client got is what the file has (same bytes, same log times)
    run = load_run(tmp_path / "run.mcap")
    assert run.complete
    assert run.results["jsbsim"].status == "interrupted"
    live_states = client.on("/jsbsim/state")
    logged = {round(t * 1e9) + run.start_time_ns for t in run.channels["/jsbsim/state"]["t"]}
    assert {ns for ns, _ in live_states} <= logged
    first = orjson.loads(live_states[0][1])
    assert set(first) == set(run.channels["/jsbsim/state"])


def test_late_client_sees_the_scene_after_the_run(tmp_path):
    proc, url = start(tmp_path, "kinematic", str(SCENARIOS / "paper.toml"), "--live",
                      "--speed", "0")  # fmt: skip
    try:
        wait_for_line(proc, "still serving")  # the run has ended, the server lingers
        run = load_run(tmp_path / "run.mcap")
        assert run.complete

        def seen(c: Client) -> bool:
            return (
                any(b'"kinematic/path/all"' in data for _, data in c.on("/scene"))
                and any(b'"kinematic_body"' in data for _, data in c.on("/tf"))
                and bool(c.on("/kinematic/state"))
            )

        with Client(url) as client:
            client.receive_until(seen)
    finally:
        code = stop(proc)
    assert code == 0  # Ctrl-C after the end: the run was complete
    scene = [orjson.loads(d) for _, d in client.on("/scene")]
    entities = {e["id"]: e for msg in scene for e in msg["entities"]}
    assert {"workspace", "obstacles", "start", "target", "kinematic_body/vehicle"} <= set(entities)
    assert len(entities["obstacles"]["spheres"]) == len(run.scenario.workspace.obstacles)
    points = entities["kinematic/path/all"]["lines"][0]["points"]
    state = run.results["kinematic"].state
    assert (points[0]["x"], points[-1]["x"]) == (state[0, 0], state[-1, 0])
    last_ns, last = client.on("/kinematic/state")[-1]
    assert orjson.loads(last)["t"] == run.results["kinematic"].t[-1]
    frames = {orjson.loads(d)["child_frame_id"] for _, d in client.on("/tf")}
    assert {"ned", "kinematic_body"} <= frames


@pytest.mark.jsbsim  # flies the c172p (`make test-fast` leaves it out)
def test_a_client_that_does_not_read_neither_slows_nor_corrupts_the_run(tmp_path):
    """A client subscribed to everything that never reads: the paced run still ends and its
    file equals the file of the same run without --live. 100 s of flight (2000 samples on
    each of the flight's channels: more than the socket buffers hold), paced to 1 s."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(LONG_FLIGHT.replace("30000.0", "100.0"))
    live_dir, plain_dir = tmp_path / "live", tmp_path / "plain"
    proc, url = start(live_dir, "run", str(scenario), "--live", "--speed", "100")
    try:
        with Client(url) as client:  # subscribes to everything, then reads no more
            client.receive_until(lambda c: "/jsbsim/state" in c.advertised)
            wait_for_line(proc, "still serving")
            # Ctrl-C while it still does not read: the server's stop waits on it (the SDK
            # sends the close frame after what is queued), the writer for the stop at most
            # writer_process.SERVER_STOP_S, and the second stop at the writer's exit is a no-op
            code = stop(proc)
    finally:
        stop(proc)
    assert code == 0
    assert "Traceback" not in proc.stderr.read()
    subprocess.run([sys.executable, "-m", "dnfsim.cli", "run", str(scenario), "--out",
                    str(plain_dir)], cwd=ROOT, check=True, capture_output=True,
                   timeout=WAIT_S)  # fmt: skip
    a, b = load_run(live_dir / "run.mcap"), load_run(plain_dir / "run.mcap")
    assert a.complete and b.complete
    assert a.summary == b.summary
    for model in ("kinematic", "jsbsim"):
        for name, value in vars(a.results[model]).items():
            if isinstance(value, np.ndarray):
                assert np.array_equal(value, vars(b.results[model])[name], equal_nan=True), name
    assert {t: len(c["t"]) for t, c in a.channels.items() if t != "/scene"} == {
        t: len(c["t"]) for t, c in b.channels.items() if t != "/scene"
    }


@pytest.mark.jsbsim  # flies the c172p (`make test-fast` leaves it out)
def test_sigkill_of_a_live_run_leaves_a_readable_log_and_no_server(tmp_path):
    scenario = tmp_path.parent / f"{tmp_path.name}-long.toml"  # not in the output folder
    scenario.write_text(LONG_FLIGHT)
    proc, url = start(tmp_path, "run", str(scenario), "--live", "--speed", "20")
    path = tmp_path / "run.mcap"
    try:
        deadline = time.monotonic() + WAIT_S
        seen = 0.0
        while seen < 5.0:  # simulated seconds of the flight in the file
            assert time.monotonic() < deadline and proc.poll() is None
            time.sleep(0.2)
            try:
                seen = float(load_channels(path).get("/jsbsim/state", {"t": [0.0]})["t"][-1])
            except LogError:
                continue
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # the run only: its writer process must cope
        proc.wait(timeout=WAIT_S)
    port = int(url.rsplit(":", 1)[1])
    deadline = time.monotonic() + WAIT_S
    while True:  # the writer process writes what it got, stops its server and ends
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
                break
            except OSError:
                assert time.monotonic() < deadline, "the live server outlived its run"
                time.sleep(0.2)
    run = load_run(path)
    assert not run.complete
    assert run.results["jsbsim"].status == "incomplete"
    assert run.results["jsbsim"].t[-1] >= seen


def test_every_channel_of_the_run_is_advertised_when_a_client_connects(tmp_path):
    # channels made while a client is connected can be refused to its subscription
    # (dnfsim.log.writer.log_channels): the log makes them all before the server starts
    scenario = nav.load_scenario(SCENARIOS / "paper.toml")
    models = ("kinematic", "jsbsim")
    with RunLog(tmp_path / "run.mcap", scenario, models=models,
                live=lv.LiveOptions(port=0, speed=0)) as log:  # fmt: skip
        with Client(lv.url("127.0.0.1", log.server.port)) as client:
            expected = {c[0] for c in log_channels(models)}
            client.receive_until(lambda c: expected <= c.advertised, seconds=10.0)
        assert {"/jsbsim/state", "/jsbsim/location", "/kinematic/clearance"} <= expected
        log.close()
    # the file has only the channels that got messages, as without the channels made first
    assert set(load_channels(tmp_path / "run.mcap")) == {"/scene", "/tf"}


def test_port_in_use_is_one_line_error(tmp_path):
    first, url = start(tmp_path / "a", "kinematic", str(SCENARIOS / "paper.toml"), "--live",
                       "--speed", "0")  # fmt: skip
    try:
        port = url.rsplit(":", 1)[1]
        p = subprocess.run([sys.executable, "-m", "dnfsim.cli", "kinematic",
                            str(SCENARIOS / "paper.toml"), "--live", "--port", port, "--out",
                            str(tmp_path / "b")], cwd=ROOT, capture_output=True, text=True,
                           timeout=WAIT_S)  # fmt: skip
    finally:
        stop(first)
    assert p.returncode == 2
    assert p.stderr.startswith(f"dnfsim: error: --live: cannot listen on ws://127.0.0.1:{port}")
    assert p.stderr.count("\n") == 1


@pytest.mark.parametrize(
    "args, message",
    [
        (["--speed", "2"], "--speed: only with --live"),
        (["--live", "--speed", "-1"], "--speed: must be a finite number >= 0"),
        (["--live", "--port", "70000"], "--port: must be in 0..65535"),
        (["--live", "--no-log"], "--live: needs the log"),
    ],
)
def test_bad_live_options(tmp_path, args, message):
    p = subprocess.run([sys.executable, "-m", "dnfsim.cli", "kinematic",
                        str(SCENARIOS / "paper.toml"), *args, "--out", str(tmp_path)], cwd=ROOT,
                       capture_output=True, text=True, timeout=WAIT_S)  # fmt: skip
    assert p.returncode == 2
    assert p.stderr.startswith(f"dnfsim: error: {message}") and p.stderr.count("\n") == 1


# --- the pacing queue -----------------------------------------------------------------------


def test_timeline_holds_a_twin_until_the_run_starts_the_clock():
    written: list[tuple[str, float]] = []

    def writer(model):
        return lambda rows: written.extend((model, t) for t, _ in rows)

    timeline = lv.Timeline(lv.Clock(1e9), twins=["kinematic"])  # everything due once started
    timeline.rows("kinematic", iter([(0.0, None), (0.5, None), (1.0, None)]), writer("kinematic"))
    timeline.call("kinematic", lambda: written.append(("kinematic end", math.nan)))
    timeline.at(0.2, lambda: written.append(("event", 0.2)))
    assert timeline.pump() is None and written == []  # a twin does not start the clock
    timeline.rows("jsbsim", iter([(0.0, None), (0.05, None)]), writer("jsbsim"))
    assert timeline.pending
    time.sleep(1e-3)
    timeline.pump()
    assert not timeline.pending
    assert written[:3] == [("kinematic", 0.0), ("kinematic", 0.5), ("kinematic", 1.0)]
    assert written[3][0] == "kinematic end"
    assert written[4:] == [("jsbsim", 0.0), ("jsbsim", 0.05), ("event", 0.2)]


def test_timeline_paces_and_hurries():
    written: list[float] = []
    timeline = lv.Timeline(lv.Clock(1e-3))  # a thousandth of real time: nothing more comes due
    rows = iter([(0.0, None), (10.0, None), (20.0, None)])
    timeline.rows("kinematic", rows, lambda due: written.extend(t for t, _ in due))
    next_due = timeline.pump()
    assert written == [0.0]
    assert next_due == pytest.approx(timeline.clock.origin + 10.0 / 1e-3)
    timeline.hurry()
    assert timeline.pump() is None and written == [0.0, 10.0, 20.0]


def test_live_options_and_url():
    assert lv.LiveOptions() == lv.LiveOptions("127.0.0.1", 8765, 1.0)
    assert not lv.LiveOptions(speed=0).paced
    assert lv.url("::1", 9) == "ws://[::1]:9" and lv.url("localhost", 9) == "ws://localhost:9"
    with pytest.raises(lv.LiveError):
        lv.LiveOptions(speed=math.inf)


def test_a_ctrl_c_just_after_still_serving_is_printed_stops_the_server(monkeypatch, capsys):
    """The Ctrl-C the "still serving" line asks for, landing right after the line is out
    (a test that waits for the line sends it at once): the server stops and
    ``serve_until_interrupted`` returns normally (the run exits 0), not with the interrupt
    (130: seen once in CI, when the line was printed before the ``try``)."""
    from dnfsim.log import live

    stopped = []
    live.linger("ws://127.0.0.1:0", lambda: stopped.append(True))

    def printed_then_ctrl_c(*args, **kwargs):
        print(*args, **kwargs)
        raise KeyboardInterrupt

    monkeypatch.setattr(live, "print", printed_then_ctrl_c, raising=False)
    try:
        served = live.serve_until_interrupted()
    except KeyboardInterrupt:
        pytest.fail("the Ctrl-C escaped serve_until_interrupted: the run would exit 130")
    assert served is True
    assert stopped == [True] and not live._lingering
    assert "still serving it on ws://127.0.0.1:0" in capsys.readouterr().out
