"""Certified stability of the hybrid force loop against the drive lag (SPEC §6).
"""
