"""The ``asvrl`` command line: ``asvrl train|evaluate|ablation|mission|export|hil|sweep|identify|reproduce|list``.

Installed as a console script (``asvrl ...``) and as ``python -m asvrl ...``. Every command parses
its flags before importing anything heavy (``asvrl --help`` loads no torch), writes under
``runs/`` by default and uses one flag vocabulary (:mod:`asvrl.cli._common`): ``--seed`` for one
seed, ``--seeds`` for a list, ``--num-envs``, ``--threads``, ``--device``, ``--out``. The scripts
under ``recipes/`` are thin examples over the same modules.
"""

from __future__ import annotations

import argparse
import importlib
import re

from asvrl.cli._common import run_command

#: command -> (module under asvrl.cli, one-line help)
COMMANDS = {
    "train": ("train", "train the capture policy with PPO (the paper's configuration by default)"),
    "evaluate": ("evaluate", "run a policy on goals under conditions, in stage 1 and/or stage 2"),
    "ablation": ("ablation", "the 14-condition ablation of two policies in both stages, with the paper's table"),
    "mission": ("mission", "search-and-capture missions on the twin (E1, E2, E3, drift, cluster)"),
    "export": ("export", "export a trained checkpoint: policy.pt, the deployment bundle, the ONNX agent model"),
    "hil": ("hil", "hardware in the loop: the onboard runtime and the twin in two processes, under faults"),
    "sweep": ("sweep", "seeds x variants x conditions x stages, train -> export -> evaluate (Ray when installed)"),
    "identify": ("identify", "identify the vessel's parameters from manoeuvre logs (CSV, ROS bags, DataFlash)"),
    "reproduce": ("reproduce", "the main job (make demo): train two policies, ablation, mission, bundle, report"),
    "list": ("listing", "what the commands take by name: conditions, presets, scenarios, experiments"),
}


def plain(text: str | None) -> str | None:
    """A docstring as help text: reStructuredText's ``literals`` and :role:`targets` as plain words."""
    if text is None:
        return None
    text = re.sub(r":[a-z]+:`~?([^`<]*?)(?: <[^>]*>)?`", lambda m: m.group(1).rsplit(".", 1)[-1] if "~" in m.group(0) else m.group(1), text)
    return re.sub(r"``([^`]+)``", r"\1", text)


def build_parser() -> argparse.ArgumentParser:
    from asvrl import __version__

    ap = argparse.ArgumentParser(prog="asvrl", description=plain(__doc__.split("\n\n")[0]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--version", action="version", version=f"asvrl {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, text) in COMMANDS.items():
        mod = importlib.import_module(f"asvrl.cli.{module}")
        p = sub.add_parser(name, help=text, description=plain(mod.__doc__), formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run, _parser=p)
    return ap


def main(argv: list[str] | None = None) -> None:
    """Entry point of the ``asvrl`` console script and ``python -m asvrl``."""
    args = build_parser().parse_args(argv)
    run, parser = args._run, args._parser
    del args._run, args._parser
    run_command(run, args, parser)


def command_main(name: str, argv: list[str] | None = None) -> None:
    """One command on its own (a recipe's ``main``): ``command_main("train")`` is ``asvrl train``."""
    module, _ = COMMANDS[name]
    mod = importlib.import_module(f"asvrl.cli.{module}")
    p = argparse.ArgumentParser(prog=f"asvrl {name}", description=plain(mod.__doc__),
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    mod.add_arguments(p)
    run_command(mod.run, p.parse_args(argv), p)
