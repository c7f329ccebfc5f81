"""JUnit XML of a validation result: one test case per metric, so CI shows each one.

A failed metric is a ``<failure>``, an undecided one (its uncertainty straddles the
tolerance) is ``<skipped>``.

Built with :mod:`xml.etree.ElementTree`, which escapes every name and message; characters
that XML 1.0 cannot carry at all (control characters from a damaged file) are replaced.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from typing import Any
from xml.etree import ElementTree as ET

from groanlab.viz.content import metric_status

_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def xml_text(value: Any) -> str:
    """``value`` as text that XML 1.0 can hold (forbidden control characters -> U+FFFD)."""
    return _NOT_XML.sub("\ufffd", str(value))


def _num(value: Any) -> str:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return f"{value:.6g}" if math.isfinite(value) else "nan"
    return "-" if value is None else xml_text(value)


def failure_message(name: str, metric: Mapping[str, Any]) -> str:
    """One line: ``r200 = 0.9 (tolerance 0.5, uncertainty 0.05) [1]``."""
    unit = metric.get("unit") or "-"
    return (f"{xml_text(name)} = {_num(metric.get('value'))} (tolerance "
            f"{_num(metric.get('tolerance'))}, uncertainty {_num(metric.get('uncertainty'))}) "
            f"[{xml_text(unit)}]")


def junit_xml(validation: Mapping[str, Any], *, suite: str) -> bytes:
    """The JUnit XML document for ``validation`` (the validation dict of docs/design.md).

    Parameters
    ----------
    validation : mapping
        ``{"verdict", "metrics": {NAME: {"value", "tolerance", "pass", ...}}, ...}``.
    suite : str
        Test-suite name, usually the recording's name.

    Returns
    -------
    bytes
        UTF-8 XML with a declaration; ``<testsuites>`` with one ``<testsuite>``.
    """
    metrics = validation.get("metrics") or {}
    outcomes = {name: metric_status(m) for name, m in metrics.items()}
    failures = sum(1 for v in outcomes.values() if v == "fail")
    skipped = sum(1 for v in outcomes.values() if v == "undecided")
    counts = {"tests": str(len(metrics)), "failures": str(failures), "errors": "0",
              "skipped": str(skipped), "time": "0"}
    root = ET.Element("testsuites", {"name": "groanlab validate", **counts})
    ts = ET.SubElement(root, "testsuite", {"name": xml_text(suite), **counts})
    props = ET.SubElement(ts, "properties")
    model = validation.get("model") or {}
    for key, value in (("verdict", validation.get("verdict")), ("model", model.get("name")),
                       ("friction", model.get("friction"))):
        if value is not None:
            ET.SubElement(props, "property", {"name": key, "value": xml_text(value)})
    for name, value in (model.get("params") or {}).items():
        ET.SubElement(props, "property", {"name": f"param.{xml_text(name)}",
                                          "value": _num(value)})
    classname = f"groanlab.validate.{xml_text(suite)}"
    for name, metric in metrics.items():
        case = ET.SubElement(ts, "testcase", {"classname": classname, "name": xml_text(name),
                                              "time": "0"})
        message = failure_message(name, metric)
        if outcomes[name] == "fail":
            fail = ET.SubElement(case, "failure", {"message": message,
                                                   "type": "MetricOutsideTolerance"})
            fail.text = xml_text(metric.get("description") or message)
        elif outcomes[name] == "undecided":
            ET.SubElement(case, "skipped", {
                "message": f"undecided: {message}, the uncertainty straddles the tolerance"})
        else:
            ET.SubElement(case, "system-out").text = message
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)
