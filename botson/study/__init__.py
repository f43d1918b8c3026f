"""The study kit: define a user study in one TOML file, run it, analyse it the way the paper did."""
