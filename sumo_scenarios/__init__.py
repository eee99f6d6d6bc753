"""The bundled SUMO scenarios, shipped as the package data `racooper_sumo.sumo_scenarios`
(read through `racooper_sumo.scenario.bundled_net`)."""
