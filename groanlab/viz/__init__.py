"""Looking at recordings and results: Rerun logging, matplotlib figures, HTML reports.

- :mod:`groanlab.viz.rerun_log`: :func:`~groanlab.viz.rerun_log.write_rrd` and live
  viewers (every ``rerun`` call lives there);
- :mod:`groanlab.viz.plots`: matplotlib figures that return a ``Figure``;
- :mod:`groanlab.viz.report`: the self-contained HTML report with ``results.json`` and
  ``junit.xml`` (:func:`~groanlab.viz.report.write_report`, ``write_index``);
- :mod:`groanlab.viz.content`: what all of them show, extracted once.

Nothing heavy (rerun, matplotlib, jinja2) is imported until a function needs it.
"""
