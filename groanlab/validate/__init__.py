"""Validation: run the matching model alongside a recording, score the fit, give a verdict.

``spec`` (the TOML validation spec), ``sensor`` (the sensor view of a simulation),
``metrics`` (fit metrics as pure functions, :data:`~groanlab.validate.metrics.METRICS`),
``compare`` (run alongside, score, verdict: :func:`~groanlab.validate.compare.validate_model`),
``calibrate`` (parameter fitting: :func:`~groanlab.validate.calibrate.fit`) and ``batch``
(many recordings against one model, in parallel, resumable).
"""
