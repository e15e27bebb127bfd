"""The ECU energy of an engagement is read from EnergyEngage samples that may be stale at the
start (previous engagement) and reset after lock-up (next engagement)."""
import math

from wetclutch.engagement import engagement_energy_kJ

NAN = math.nan


def test_growing_then_held_after_lock():
    assert engagement_energy_kJ([0.0, 2.5, 7.0, 9.8, 9.8, 9.8], lock_i=3) == 9.8


def test_reset_after_lockup_is_not_reported():
    # the demo case: the last EnergyWear frame came after the ECU started a new engagement
    assert engagement_energy_kJ([0.0, 4.0, 9.7, 9.73, 0.0, 0.0], lock_i=3) == 9.73


def test_stale_previous_engagement_before_start_is_dropped():
    # --repeat: the first sample still carries engagement N-1 (12 kJ), then the reset of N
    assert engagement_energy_kJ([12.0, 12.0, 0.3, 5.0, 9.9, 9.9], lock_i=4) == 9.9


def test_missing_samples_are_skipped_and_no_data_gives_none():
    assert engagement_energy_kJ([NAN, 1.0, NAN, 3.0], lock_i=None) == 3.0
    assert engagement_energy_kJ([NAN, NAN], lock_i=None) is None
    assert engagement_energy_kJ([], lock_i=None) is None
