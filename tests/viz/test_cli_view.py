"""``groanlab view``: to an .rrd file, to a running viewer, and its errors."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import time

import numpy as np
import pytest

import groanlab
from groanlab.cli import main
from groanlab.recording import Signal
from groanlab.viz.rerun_log import entity_part

from .conftest import FS, stick_slip_recording
from .rrd_reading import column, rerun_env, temporal_row_counts, text_document

HOSTILE = ("<script>alert(1)</script>", "../../x")


@pytest.fixture(scope="module")
def rig_csv(tmp_path_factory):
    """A CSV recording with pad/disc/rel_vel and two hostile channel names."""
    folder = tmp_path_factory.mktemp("rig")
    rec = stick_slip_recording(synthetic=False).replace(start_ns=None)
    n = rec["rel_vel"].n
    for i, name in enumerate(HOSTILE):
        rec = rec.with_signal(Signal(name, np.sin(np.arange(n) * (i + 1) / 50), "V", fs=FS))
    path = folder / "rig.csv"
    groanlab.write(rec, path)
    return path


def _view(capsys, *args):
    code = main(["view", *map(str, args)])
    out, err = capsys.readouterr()
    return code, out, err


def test_view_to_rrd_logs_every_sample_and_escapes_names(tmp_path, capsys, rig_csv):
    out_file = tmp_path / "v.rrd"
    code, out, _ = _view(capsys, rig_csv, "--rrd", out_file, "--json")
    assert code == 0
    data = json.loads(out)
    assert data["target"] == "rrd" and data["samples"] == sum(data["entities"].values())
    assert temporal_row_counts(out_file) == data["entities"]
    rec = groanlab.read(rig_csv)
    for name in HOSTILE:
        assert data["entities"][f"measured/channels/{entity_part(name)}"] == rec[name].n
    assert data["entities"]["measured/pad/raw"] == rec.by_role("pad_accel").n
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.rrd"]


def test_view_with_a_model_run_alongside(tmp_path, capsys, rig_csv):
    out_file = tmp_path / "m.rrd"
    code, out, _ = _view(capsys, rig_csv, "--rrd", out_file, "--model", "caliper-disc-2dof",
                         "--set", "F=12", "--transient", "0.2", "--from", "0.5")
    assert code == 0 and "caliper-disc-2dof" in out
    counts = temporal_row_counts(out_file)
    n = groanlab.read(rig_csv, t_from=0.5).by_role("pad_accel").n
    assert counts["measured/pad/raw"] == counts["simulated/pad/raw"] == n
    assert counts["simulated/stick/state"] == n


def test_view_takes_a_toml_model_a_friction_law_a_channel_map_and_saves_the_blueprint(
        tmp_path, capsys, rig_csv):
    from groanlab.models.presets import preset
    from groanlab.models.toml import save_model

    model_file = tmp_path / "rig_model.toml"
    save_model(preset("caliper-disc-2dof", F=12.0), model_file)
    mapping = tmp_path / "map.toml"
    mapping.write_text('[channels.pad_accel]\nsource = "Pad accel X"\nfactor = 2.0\n'
                       '[channels]\ndisc_accel = "Disc accel"\n', encoding="utf-8")
    out_file, rbl = tmp_path / "t.rrd", tmp_path / "layout.rbl"
    code, out, _ = _view(capsys, rig_csv, "--rrd", out_file, "--model", model_file,
                         "--friction", "stribeck", "--channels", mapping, "--blueprint", rbl,
                         "--transient", "0.2", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["blueprint"] == str(rbl) and rbl.stat().st_size > 0
    counts = temporal_row_counts(out_file)
    n = groanlab.read(rig_csv).by_role("pad_accel").n
    assert counts["measured/pad/raw"] == counts["simulated/pad/raw"] == n
    raw = groanlab.read(rig_csv)["Pad accel X"].values
    np.testing.assert_allclose(column(out_file, "measured/pad/raw", "Scalars:scalars"),
                               2.0 * raw)  # the map's calibration was applied
    conditions = text_document(out_file, "validation/conditions")
    assert "| mu\\_H | 0\\.6 | 1 |" in conditions  # the --friction law's coefficients


@pytest.mark.parametrize("args, message", [
    (["--rrd", "{tmp}/a.rrd", "--pad", "nope"], "no channel 'nope'"),
    (["--rrd", "{tmp}"], "is a directory"),
    (["--rrd", "{tmp}/a.rrd", "--model", "nope"], "unknown preset 'nope'"),
    (["--rrd", "{tmp}/a.rrd", "--highpass", "x"], "--highpass"),
    (["--rrd", "{tmp}/a.rrd", "--connect", "url"], "not allowed with argument"),
])
def test_view_errors_are_one_line_exit_2(tmp_path, capsys, rig_csv, args, message):
    args = [a.format(tmp=tmp_path) for a in args]
    try:
        code, _, err = _view(capsys, rig_csv, *args)
    except SystemExit as exc:  # argparse usage errors
        code, err = exc.code, capsys.readouterr().err
    assert code == 2
    errors = [line for line in err.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and message in errors[0], err
    assert "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_view_missing_file_exit_2(tmp_path, capsys):
    code, _, err = _view(capsys, tmp_path / "none.csv", "--rrd", tmp_path / "x.rrd")
    assert code == 2 and err.startswith("error:") and "none.csv" in err


def _counts_so_far(path):
    """Row counts of an .rrd a server is still writing (``None`` while mid-frame)."""
    try:
        return temporal_row_counts(path) if path.exists() else None
    except RuntimeError:  # the last frame is not complete yet
        return None


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.filterwarnings("ignore:RRD file has no footer")  # a live stream saved as is
def test_view_connects_to_a_running_rerun_server(tmp_path, capsys, rig_csv):
    """``--connect URL`` streams to a live gRPC server (here one that saves to disk)."""
    port = _free_port()
    saved = tmp_path / "saved.rrd"
    proc = subprocess.Popen([shutil.which("rerun"), "--bind", "127.0.0.1", "--port", str(port),
                             "--save", str(saved)],
                            env=rerun_env(tmp_path / "home"), start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            assert time.monotonic() < deadline and proc.poll() is None, "rerun did not start"
            time.sleep(0.2)
        url = f"rerun+http://127.0.0.1:{port}/proxy"
        code, out, _ = _view(capsys, rig_csv, "--connect", url, "--json")
        assert code == 0
        expected = json.loads(out)["entities"]
        deadline = time.monotonic() + 60
        while _counts_so_far(saved) != expected:
            assert time.monotonic() < deadline, "the server did not save everything"
            time.sleep(0.3)
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)
    assert temporal_row_counts(saved) == expected


def _listening_sockets(pid: int) -> dict[int, list[str]]:
    """Local addresses every process of the tree ``pid`` listens on, as ``ss -ltnp`` sees
    them (pid -> ["ADDR:PORT", ...])."""
    import psutil

    pids = [pid, *(c.pid for c in psutil.Process(pid).children(recursive=True))]
    lines = subprocess.run(["ss", "-H", "-ltnp"], capture_output=True, text=True,
                           check=True).stdout.splitlines()
    return {p: [line.split()[3] for line in lines if f"pid={p}," in line] for p in pids}


def test_view_serves_the_web_viewer_until_interrupted(tmp_path, rig_csv):
    """``--serve-web`` serves the bundled web viewer over HTTP, every port it opens on
    127.0.0.1 only (the address it prints); Ctrl-C ends it and its server cleanly."""
    import sys
    import urllib.request

    web, grpc = _free_port(), _free_port()
    proc = subprocess.Popen([sys.executable, "-m", "groanlab", "view", str(rig_csv),
                             "--serve-web", "--web-port", str(web), "--grpc-port", str(grpc),
                             "--json"], env=rerun_env(tmp_path / "home"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                page = urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=5).read()
                break
            except OSError:
                assert time.monotonic() < deadline and proc.poll() is None, proc.stderr.read()
                time.sleep(0.3)
        assert b"<html" in page.lower() and b"rerun" in page.lower()
        listening = _listening_sockets(proc.pid)
        addresses = sorted(a for found in listening.values() for a in found)
        assert addresses == sorted([f"127.0.0.1:{web}", f"127.0.0.1:{grpc}"]), listening
        lines = []  # the JSON summary is printed once everything is logged
        while not lines or lines[-1] != "}\n":
            lines.append(proc.stdout.readline())
            assert lines[-1], proc.stderr.read()
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    data = json.loads("".join(lines))
    assert data["target"] == "serve_web"
    assert data["url"] == f"rerun+http://127.0.0.1:{grpc}/proxy" and data["bind"] == "127.0.0.1"
    assert data["web_url"].startswith(f"http://127.0.0.1:{web}/?url=")
    still = subprocess.run(["ss", "-H", "-ltn"], capture_output=True, text=True).stdout
    assert not any(a.endswith((f":{web}", f":{grpc}"))  # its server ended with it
                   for a in (line.split()[3] for line in still.splitlines()))
    assert data["samples"] == sum(data["entities"].values()) > 0


@pytest.mark.parametrize(("flags", "named"), [
    (["--bind", "example.org"], "--bind"),
    (["--web-port", "70000"], "--web-port"),
    (["--grpc-port", "x"], "--grpc-port"),
])
def test_view_refuses_a_bad_bind_address_or_port(capsys, rig_csv, flags, named):
    code = main(["view", str(rig_csv), "--serve-web", *flags])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: {named}"), err


def test_view_refuses_a_busy_grpc_port(capsys, rig_csv):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        code = main(["view", str(rig_csv), "--serve-web", "--grpc-port", str(port),
                     "--web-port", str(_free_port())])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and err[-1].startswith(f"error: --grpc-port {port}: cannot listen"), err


def test_a_bind_address_off_loopback_is_warned_about():
    import argparse

    from groanlab.cli.view import _serve_options
    from groanlab.errors import GroanlabWarning

    args = argparse.Namespace(serve_web=True, bind="0.0.0.0", web_port="9100", grpc_port=None)
    with pytest.warns(GroanlabWarning, match="open to every machine"):
        assert _serve_options(args) == {"bind": "0.0.0.0", "web_port": 9100, "grpc_port": None}
    args.bind = "::1"
    assert _serve_options(args)["bind"] == "::1"  # loopback: no warning (pytest's default)
