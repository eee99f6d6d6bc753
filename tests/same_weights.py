"""Comparing two agents' weights, name by name, in the tests of HPPO and the set network."""

import torch

from racooper_sumo.rl.hppo import HPPOAgent


def parameters(agent: HPPOAgent) -> dict[str, torch.Tensor]:
    return {name: value.detach().clone() for name, value in agent.state_dict().items()}


def assert_same_parameters(a: HPPOAgent, b: HPPOAgent, atol: float = 0.0) -> None:
    """The same names and, within ``atol`` (0: to the bit), the same values."""
    pa, pb = parameters(a), parameters(b)
    assert pa.keys() == pb.keys()
    for name in pa:
        torch.testing.assert_close(pa[name], pb[name], rtol=0.0, atol=atol, msg=name)
