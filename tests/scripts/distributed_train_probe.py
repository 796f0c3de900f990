"""Run train.py's training under torchrun and dump each rank's final actor weights and seed (for the test)."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

import torch  # noqa: E402

from squid.rl import training  # noqa: E402
from squid.utils.helpers import get_args  # noqa: E402


def main() -> None:
    """Train, then write actor_rank<r>.pt and seed_rank<r>.txt into the dump folder (argv[1])."""
    dump = sys.argv.pop(1)
    from squid.rl import runner as runner_mod

    captured = {}
    original = runner_mod.SquidOnPolicyRunner.learn

    def learn(self, *a, **k):
        original(self, *a, **k)
        captured["actor"] = {k: v.detach().cpu() for k, v in self.alg.actor.state_dict().items()}
        captured["seed"] = self.env.seed

    runner_mod.SquidOnPolicyRunner.learn = learn
    training.train(get_args("probe"))
    rank = int(os.environ["RANK"])
    torch.save(captured["actor"], os.path.join(dump, f"actor_rank{rank}.pt"))
    open(os.path.join(dump, f"seed_rank{rank}.txt"), "w").write(str(captured["seed"]))


if __name__ == "__main__":
    main()
