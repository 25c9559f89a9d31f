"""The five Table I metrics and the extras, computed from trial logs only (never from live simulator state)."""
