"""Pure array functions for signal processing: no groanlab objects, only numpy arrays.

``filters`` (high/low/band-pass, detrend, integration), ``spectral`` (PSD, spectrogram,
peaks, r200, centroid) and ``stickslip`` (stick phases, stick-slip events, episodes).
:class:`groanlab.recording.Signal` wraps them as thin methods.
"""
