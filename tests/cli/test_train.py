"""``brachiation-mj train``'s options become its configuration field by field."""

from __future__ import annotations

from pathlib import Path

from brachiation_mj.cli.commands.train import config_from_args
from brachiation_mj.cli.main import build_parser
from brachiation_mj.rl.config import Hyperparameters, LadderConfig, TrainConfig


def test_swing_options_set_the_fields_of_the_same_names_and_the_rest_keep_their_defaults():
    argv = "train swing --seed 3 --steps 4096 --num-envs 8 --gamma 0.9 --use-sde --reward potential --threads 2"
    args = build_parser().parse_args([*argv.split(), "--randomize", "realistic", "--out", "runs/x"])
    hp = config_from_args(Hyperparameters, args)
    assert (hp.num_envs, hp.gamma, hp.use_sde, hp.reward) == (8, 0.9, True, "potential")
    assert (hp.n_epochs, hp.learning_rate, hp.net_arch) == (10, 3e-4, (128, 128))  # no options: defaults
    config = config_from_args(TrainConfig, args, hyperparameters=hp)
    assert config == TrainConfig(
        out=Path("runs/x"), seed=3, steps=4096, hyperparameters=hp, randomize="realistic", threads=2
    )


def test_ladder_options_set_every_field_of_the_ladder_configuration():
    args = build_parser().parse_args("train ladder --bars 5 --seed 2 --minutes 1.5 --gamma 0.99".split())
    assert config_from_args(LadderConfig, args) == LadderConfig(
        out=Path("runs/ladder"), bars=5, seed=2, minutes=1.5, gamma=0.99
    )
