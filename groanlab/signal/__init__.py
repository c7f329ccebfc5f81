"""Pure array functions for signal processing: no groanlab objects, only numpy arrays.

``filters`` (high/low/band-pass, detrend, integration), ``streaming`` (chunked zero-phase
filter and Welch PSD for long signals), ``spectral`` (PSD, spectrogram, peaks, r200,
centroid), ``stickslip`` (stick phases from pad and disc), ``edges`` (their edges
placed to a fraction of a sample), ``slipevents`` (friction-force
drops, groan episodes), ``phases`` (the StickPhases result) and ``intervals`` (runs,
robust noise levels). :class:`groanlab.recording.Signal` wraps them as thin methods.
"""
