# Paced at wall-clock speed so a test can kill the recorder mid-run (crash safety).
seed: 3
duration: 30
realtime_factor: 1
components:
  - name: walk
    type: util.random_walk
    params: {rate_hz: 200}
record:
  file: recording.mcap
  chunk_s: 1.0
