"""Configuration: Table I defaults, construction checks, strict TOML overrides."""

import dataclasses

import pytest

from racooper_sumo.config import (
    ChannelConfig,
    ConfigError,
    SimConfig,
    TimingConfig,
    TrafficConfig,
    load_config,
)


def test_defaults_match_table_one():
    config = SimConfig()
    assert config.channel.num_links == 4
    assert config.channel.num_rbs == 2
    assert config.channel.carrier_hz == 5.9e9
    assert config.channel.rsu_height_m == 25.0
    assert config.channel.power_levels_dbm == (23.0, 10.5, -100.0)
    assert config.channel.noise_dbm == -114.0
    assert config.timing.steps_per_period == 40
    assert config.timing.substeps_per_step == 5
    assert config.channel.rb_bandwidth_hz == pytest.approx(1.5e6)
    assert config.traffic.max_speed_kmh == 25.0


def test_noise_from_psd_is_n0_times_rb_bandwidth():
    channel = ChannelConfig(noise_from_psd=True, bandwidth_hz=2e6, num_rbs=2)
    assert channel.noise_dbm == pytest.approx(-174.0 + 60.0)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"period_ms": 200, "step_ms": 7}, "multiple of timing.step_ms"),
        ({"step_ms": 5, "substep_ms": 2}, "multiple of timing.substep_ms"),
        ({"period_ms": 0}, "positive whole number"),
    ],
)
def test_timing_checks(kwargs, fragment):
    with pytest.raises(ConfigError, match=fragment):
        TimingConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        ({"bandwidth_hz": 0.0}, "bandwidth_hz"),
        ({"num_links": 0}, "num_links"),
        ({"num_rbs": 0}, "num_rbs"),
        ({"power_levels_dbm": (40.0,)}, "power_levels_dbm"),
        ({"fading_mode": "rician"}, "fading_mode"),
    ],
)
def test_channel_checks(kwargs, fragment):
    with pytest.raises(ConfigError, match=fragment):
        ChannelConfig(**kwargs)


def test_traffic_checks():
    with pytest.raises(ConfigError, match="density_veh_per_h"):
        TrafficConfig(density_veh_per_h=-1)
    with pytest.raises(ConfigError, match="max_speed_kmh"):
        TrafficConfig(max_speed_kmh=0)


def test_toml_overrides_fields(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(
        "seed = 7\n[channel]\nbandwidth_hz = 2.5e6\npower_levels_dbm = [23, 0]\n"
        "[timing]\nperiod_ms = 100\n"
    )
    config = load_config(path)
    assert config.seed == 7
    assert config.channel.bandwidth_hz == 2.5e6
    assert config.channel.power_levels_dbm == (23.0, 0.0)
    assert config.timing.period_ms == 100
    assert config.timing.steps_per_period == 20
    assert dataclasses.replace(config.traffic) == TrafficConfig()


def test_unknown_key_names_dotted_path_and_known_keys(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[channel]\nbandwidht_hz = 1e6\n")
    with pytest.raises(ConfigError) as err:
        load_config(path)
    message = str(err.value)
    assert "config.channel.bandwidht_hz: unknown key" in message
    assert "bandwidth_hz" in message and "num_rbs" in message


def test_toml_value_checked_at_construction(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[timing]\nstep_ms = 7\n")
    with pytest.raises(ConfigError, match="multiple"):
        load_config(path)


def test_toml_wrong_type_and_missing_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text('[timing]\nperiod_ms = "long"\n')
    with pytest.raises(ConfigError, match="config.timing.period_ms"):
        load_config(path)
    with pytest.raises(ConfigError, match="not found"):
        load_config(tmp_path / "absent.toml")
