"""arso: sensorless state estimation of flexible plants from actuator encoder and current."""
