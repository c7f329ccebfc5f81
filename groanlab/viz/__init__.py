"""Looking at recordings and results: Rerun logging, matplotlib figures, HTML reports.

- :func:`write_rrd` (in :mod:`groanlab.viz.rerun_log`, where every ``rerun`` call
  lives) writes recordings, analyses and a validation result to an ``.rrd`` file;
  :func:`~groanlab.viz.rerun_log.log_live` sends them to a viewer;
- :func:`write_report` / :func:`write_index` / :func:`report_dir`
  (:mod:`groanlab.viz.report`): the self-contained HTML report with ``results.json`` and
  ``junit.xml``, and the batch index;
- :mod:`groanlab.viz.plots`: matplotlib figures that return a ``Figure``;
- :mod:`groanlab.viz.content`: what all of them show, extracted once.

rerun, matplotlib and jinja2 are imported only when a function needs them.
"""

from groanlab.viz.report import report_dir, write_index, write_report
from groanlab.viz.rerun_log import write_rrd

__all__ = ["report_dir", "write_index", "write_report", "write_rrd"]
