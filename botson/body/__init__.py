"""The body organ: simulated, serial (real firmware) or none; chosen by URI in botson.body.factory."""
