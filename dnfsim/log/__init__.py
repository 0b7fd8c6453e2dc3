"""Run logs: MCAP writing (in process or in a writer process), reading back, Foxglove
messages, the channel tables of every model, and exports (CSV, Tacview ACMI)."""
