"""The validation report: HTML, results.json, junit.xml, batch index, hostile names."""

from __future__ import annotations

import json
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from groanlab.analysis import Analysis
from groanlab.errors import GroanlabError
from groanlab.signal.stickslip import stick_from_mask
from groanlab.viz.report import report_dir, write_index, write_report
from groanlab.viz.report.render import software_versions

from .conftest import stick_slip_recording, validation_result

HOSTILE = ("<script>alert(1)</script>", "../../x")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    measured = stick_slip_recording(synthetic=False, extra_names=HOSTILE)
    measured = measured.replace(source="../../rig <b>.csv")
    simulated = stick_slip_recording(synthetic=True)
    validation = validation_result(passed=False)
    validation["metrics"]["r200"]["value"] = float("nan")
    written = write_report(out, measured=measured, simulated=simulated, validation=validation,
                           analyses={"measured": Analysis(
                               features={"r200": np.float64(0.4)},
                               stick=stick_from_mask(np.arange(measured["rel_vel"].n) < 400,
                                                     measured["rel_vel"].fs))}, pdf=False)
    return out, written


def test_files_are_written_inside_the_folder_only(report):
    out, written = report
    assert sorted(p.name for p in out.iterdir()) == ["junit.xml", "report.html",
                                                     "results.json"]
    assert all(p.parent == out for p in written.paths.values())
    assert not list(out.parent.glob("x")) and not list(out.parent.parent.glob("x"))


def test_results_json_is_the_validation_result_plus_analyses(report):
    out, _ = report
    doc = json.loads((out / "results.json").read_text())
    assert doc["verdict"] == "fail"
    assert doc["metrics"]["stick_slip_frequency_hz"] == {
        "value": 40.2, "tolerance": 2.0, "pass": True, "uncertainty": 0.3, "unit": "Hz",
        "description": "stick-slip frequency difference"}
    assert doc["metrics"]["r200"]["value"] is None  # NaN is not JSON
    assert doc["analyses"]["measured"]["r200"] == 0.4
    assert doc["model"]["params"] == {"k1": 2e4, "F_N": 800.0}


def test_junit_has_one_case_per_metric_with_value_and_tolerance(report):
    out, _ = report
    root = ET.parse(out / "junit.xml").getroot()
    assert root.tag == "testsuites"
    assert root.attrib["tests"] == "2" and root.attrib["failures"] == "1"
    (suite,) = root.findall("testsuite")
    assert suite.attrib["name"] == "rig <b>.csv"
    cases = {c.attrib["name"]: c for c in suite.findall("testcase")}
    assert set(cases) == {"stick_slip_frequency_hz", "r200"}
    assert cases["stick_slip_frequency_hz"].find("failure") is None
    failure = cases["r200"].find("failure")
    assert failure.attrib["message"] == "r200 = nan (tolerance 0.5, uncertainty 0.05) [1]"
    props = {p.attrib["name"]: p.attrib["value"] for p in suite.iter("property")}
    assert props["verdict"] == "fail" and props["param.k1"] == "20000"


def test_junit_marks_undecided_metrics_skipped(tmp_path):
    validation = validation_result(passed=True)
    validation["verdict"] = "undecided"
    validation["metrics"]["r200"].update({"pass": False, "status": "undecided"})
    write_report(tmp_path, measured=stick_slip_recording(synthetic=False), validation=validation,
                 pdf=False)
    root = ET.parse(tmp_path / "junit.xml").getroot()
    assert root.attrib["failures"] == "0" and root.attrib["skipped"] == "1"
    cases = {c.attrib["name"]: c for c in root.iter("testcase")}
    assert cases["r200"].find("failure") is None
    assert "undecided" in cases["r200"].find("skipped").attrib["message"]
    html = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "UNDECIDED (1 passed / 0 failed / 1 undecided)" in html


def test_html_escapes_every_untrusted_name(report):
    out, _ = report
    html = (out / "report.html").read_text()
    assert "<script" not in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "rig &lt;b&gt;.csv" in html and "<b>" not in html
    assert "../../x" in html
    assert "http://" not in html.replace('xmlns="http://www.w3.org/2000/svg"', "").replace(
        'xmlns:xlink="http://www.w3.org/1999/xlink"', "").split("<metadata>")[0]
    assert html.count("<svg") == html.count("<figure") >= 7
    assert "Content-Security-Policy" in html


def test_html_lists_history_calibration_metrics_and_software(report):
    out, _ = report
    html = (out / "report.html").read_text()
    assert "<li>read from rig.csv</li>" in html and "<li>scale x9.80665</li>" in html
    assert 'class="metric fail"' in html and 'class="metric pass"' in html
    for name, version in software_versions().items():
        assert f"<th>{name}</th><td>{version}</td>" in html
    for lib in ("numpy", "scipy", "numba", "rerun-sdk"):
        assert f"<th>{lib}</th>" in html


def test_report_without_validation_has_no_junit(tmp_path):
    rec = stick_slip_recording(synthetic=False)
    written = write_report(tmp_path, measured=rec, pdf=False)
    assert set(written.paths) == {"report", "results"}
    assert json.loads(written.results.read_text())["verdict"] is None
    html = written.report.read_text()
    assert "no validation" in html and 'data-missing="psd_force_full"' in html
    assert 'href="junit.xml"' not in html


def test_report_dir_cannot_escape(tmp_path):
    for name in (*HOSTILE, "..", "/etc/passwd", "a/../../b", ""):
        target = report_dir(tmp_path, name)
        assert target.parent == tmp_path.resolve()
        assert target.name not in ("", ".", "..")


def test_index_links_reports_and_refuses_outside_paths(tmp_path):
    entries = []
    for name, passed in (("<script>alert(1)</script>.csv", True), ("../../x.mcap", False)):
        folder = report_dir(tmp_path, name)
        written = write_report(folder, measured=stick_slip_recording(synthetic=False), pdf=False,
                               validation=validation_result(passed=passed))
        entries.append({"name": name, "report": written.report,
                        "validation": validation_result(passed=passed)})
    entries.append({"name": "broken.csv", "report": None, "error": "no such file"})
    index = write_index(tmp_path, entries)
    html = index.read_text()
    assert "<script" not in html and "&lt;script&gt;alert(1)&lt;/script&gt;.csv" in html
    assert 'href="script_alert_1_script_.csv/report.html"' in html
    assert 'href="x.mcap/report.html"' in html
    assert "1/3 recordings passed" in html and "no such file" in html
    with pytest.raises(GroanlabError, match="outside"):
        write_index(tmp_path / "sub", [{"name": "a", "report": tmp_path / "report.html"}])


def test_bad_output_folder_and_empty_input(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(GroanlabError, match="not a folder"):
        write_report(blocker, measured=stick_slip_recording(synthetic=False), pdf=False)
    with pytest.raises(GroanlabError, match="give a measured"):
        write_report(tmp_path / "r", pdf=False)


def test_calibration_column_and_control_characters(tmp_path):
    """Calibrated channels show how raw values became SI; names with control characters
    (a damaged logger) still give valid XML and escaped HTML."""
    from groanlab.io.channels import Channel, apply_mapping

    raw = stick_slip_recording(synthetic=False)
    rec = apply_mapping(raw, {"pad_accel": Channel("pad_accel", "Pad accel X", factor=2.0,
                                                   sign=-1)})
    validation = validation_result()
    validation["metrics"]["bell\x07metric"] = {"value": 1.0, "tolerance": 0.5, "pass": False,
                                               "unit": "m\x00s"}
    written = write_report(tmp_path, measured=rec, validation=validation, pdf=False)
    html = written.report.read_text()
    assert "<td>Pad accel X, x 2, sign flipped</td>" in html
    cases = ET.parse(written.junit).getroot().iter("testcase")
    assert "bell\ufffdmetric" in {c.attrib["name"] for c in cases}
    assert json.loads(written.results.read_text())["metrics"]["bell\x07metric"]["unit"] \
        == "m\x00s"
