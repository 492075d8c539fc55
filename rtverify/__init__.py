"""rtverify: verifier for robust force control of an RT robot."""
