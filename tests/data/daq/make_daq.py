"""Write the DAQ export samples of this folder (deterministic): ``python make_daq.py [DIR]``.

Each file has the shape its software documents or writes (rows, labels, delimiter,
decimal mark, units), with synthetic values (a 150 Hz pad/disc vibration, a steady
pressure): they test reading, not analysis.

- ``ni_export.csv``: NI-style metadata rows (``Timestamp``, ``Interval``, ``Channel
  name``, ``Unit``), one value per channel after the label; data rows hold the
  channel values only, the time comes from ``Timestamp`` + ``Interval`` (2 kHz).
- ``servo_two_header_rows.csv``: a servo-drive trace: names on the first row,
  descriptions with units in parentheses on the second, time in ms (4 kHz).
- ``catman_semicolon.csv``: HBM catman-style ASCII export: ``key;value`` preamble with
  ``Messrate;25600 Hz``, a blank line, names and units rows, ``;`` and decimal commas,
  no time column, Latin-1.
- ``dewesoft_ms.csv``: Dewesoft-style export: a free-text title, ``Start time:``, and
  ``Time [ms]`` printed with 5 decimals at 25.6 kHz (39.0625 us, so every time stamp
  is rounded), accelerations in g, a microphone in Pa.
- ``preamble_data_rate.csv``: ``#`` comment preamble with ``data_rate = 2000.0 Hz``,
  no time column, a disc temperature in °C.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def _vibration(n: int, fs: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    pad = np.sin(2 * np.pi * 150 * t) + 0.02 * rng.standard_normal(n)
    disc = 0.4 * np.sin(2 * np.pi * 150 * t + 0.3) + 0.02 * rng.standard_normal(n)
    return pad, disc


def ni_export(n: int = 200) -> str:
    pad, disc = _vibration(n, 2000.0, 1)
    rows = ["Timestamp,2020-03-16 17:04:51.000000,2020-03-16 17:04:51.000000",
            "Interval,0.0005,0.0005", "Channel name,Caliper accel X,Disc accel X",
            "Unit,g,g"]
    rows += [f"{a:.6f},{b:.6f}" for a, b in zip(pad / 9.80665, disc / 9.80665, strict=True)]
    return "\n".join(rows) + "\n"


def servo(n: int = 200) -> str:
    fs = 4000.0
    t_ms = np.arange(n) / fs * 1e3
    rows = ["Time,n_wheel,F_fric,p_brake",
            "Trace time (ms),Wheel speed actual value (rpm),Friction force (kN),"
            "Brake pressure (bar)"]
    rng = np.random.default_rng(2)
    for k, t in enumerate(t_ms):
        rows.append(f"{t:.3f},{12.0 + 0.1 * np.sin(k / 7):.4f},"
                    f"{1.5 + 0.05 * rng.standard_normal():.5f},{20.0 + 0.01 * k:.3f}")
    return "\n".join(rows) + "\n"


def catman(n: int = 256) -> str:
    pad, disc = _vibration(n, 25600.0, 3)
    rows = ["Datei;C:\\catmanAP\\Daten\\Kriechen_12.bin", "Kommentar;Kriechgeräusch Versuch 12",
            "Messrate;25600 Hz", "Anzahl Kanäle;3", "",
            "Belag Beschl. X;Scheibe Beschl. X;Bremsdruck", "m/s²;m/s²;bar"]
    for k in range(n):
        rows.append(";".join(f"{v:.5f}".replace(".", ",") for v in
                             (pad[k], disc[k], 18.0 + 0.001 * k)))
    return "\r\n".join(rows) + "\r\n"


def dewesoft(n: int = 2560) -> str:
    fs = 25600.0
    pad, disc = _vibration(n, fs, 4)
    rng = np.random.default_rng(5)
    mic = 0.2 * np.sin(2 * np.pi * 150 * np.arange(n) / fs) + 0.01 * rng.standard_normal(n)
    rows = ["Dewesoft X3 data export", "Start time: 2023-04-12 09:31:05.250", "",
            "Time [ms],Caliper accel X [g],Disc accel X [g],Mic 01 [Pa]"]
    for k in range(n):
        rows.append(f"{k * 1e3 / fs:.5f},{pad[k] / 9.80665:.6f},{disc[k] / 9.80665:.6f},"
                    f"{mic[k]:.5f}")
    return "\n".join(rows) + "\n"


def preamble_rate(n: int = 300) -> str:
    pad, _ = _vibration(n, 2000.0, 6)
    rows = ["# Rig 3 creep groan, run 17", "# operator: K.", "# data_rate = 2000.0 Hz",
            "Pad accel X [m/s^2],p_brake [bar],T_disc [°C]"]
    rows += [f"{pad[k]:.6f},{15.0 + 0.001 * k:.4f},{85.0 + 0.01 * k:.2f}" for k in range(n)]
    return "\n".join(rows) + "\n"


FILES = {"ni_export.csv": (ni_export, "utf-8"),
         "servo_two_header_rows.csv": (servo, "utf-8"),
         "catman_semicolon.csv": (catman, "latin-1"),
         "dewesoft_ms.csv": (dewesoft, "utf-8"),
         "preamble_data_rate.csv": (preamble_rate, "utf-8")}


def main(folder: Path = HERE) -> None:
    for name, (make, encoding) in FILES.items():
        (folder / name).write_bytes(make().encode(encoding))
        print(f"{folder / name}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
