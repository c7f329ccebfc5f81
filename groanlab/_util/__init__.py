"""Layer-0 helpers: atomic outputs, JSON values, parallel map, progress, unit table,
kernel cache, resume keys; they import nothing from groanlab but its errors."""
