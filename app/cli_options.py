"""Where an option stands on the ``vdc-lab`` command line: before the command, or after it.

``vdc-lab`` alone is ``vdc-lab serve``, so the top level takes the serving
options too (``--host``, ``--port``, ``--rendering``, ...).  The rule, for
every option the top level shares with some command (found from the
parsers, not from a list of names):

* given before the command, it is that command's own option when the
  command takes it (``vdc-lab --port 8123 replay LOG`` serves on 8123), and
  it is refused, naming the commands that take it, when the command does
  not (``vdc-lab --rendering compensated replay LOG``);
* given on both sides with different values, it is refused;
* a value the command's own option would refuse (its choices) is refused.

Top-level options no command shares (``--log-level``) apply to every command.

Contract: :func:`parse_command_line` returns the parsed arguments in which
every option given is honoured, or exits through ``parser.error`` (status 2,
a message naming the option) when one cannot be.
"""

from __future__ import annotations

import argparse
from typing import Callable, Iterator

#: Prefix of a top-level option's destination in the parse that tells the two sides apart.
_TOP = "top-level:"


class CommandParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` that remembers its options and its commands (for the rule above)."""

    def __init__(self, *args, **kwargs) -> None:
        self.options: list[argparse.Action] = []  # before super(): it adds --help
        self.commands: dict[str, CommandParser] = {}
        self.command_dest: str | None = None
        super().__init__(*args, **kwargs)

    def add_argument(self, *args, **kwargs) -> argparse.Action:
        action = super().add_argument(*args, **kwargs)
        if action.option_strings and action.dest != "help":
            self.options.append(action)
        return action

    def add_subparsers(self, **kwargs):
        action = super().add_subparsers(**kwargs)
        self.commands = action.choices  # filled as commands are added
        self.command_dest = action.dest
        return action


def _walk(parser: CommandParser,
          path: tuple[str, ...] = ()) -> Iterator[tuple[tuple[str, ...], CommandParser]]:
    """Every command below ``parser`` with its path, e.g. (("sweep", "envelope"), parser)."""
    for name, sub in parser.commands.items():
        yield (*path, name), sub
        yield from _walk(sub, (*path, name))


def _shared(parser: CommandParser) -> list[argparse.Action]:
    """The top-level options that some command also takes."""
    below = {flag for _, sub in _walk(parser) for a in sub.options for flag in a.option_strings}
    return [a for a in parser.options if set(a.option_strings) & below]


def _given(build: Callable[[], CommandParser], argv: list[str]) -> dict:
    """Which options ``argv`` gives, and where: a parse without defaults in
    which the shared top-level options keep destinations of their own."""
    parser = build()
    for action in _shared(parser):
        action.dest = _TOP + action.dest
    for _, p in [((), parser), *_walk(parser)]:
        for action in p.options:
            action.default = argparse.SUPPRESS
    return vars(parser.parse_args(argv))


def parse_command_line(build: Callable[[], CommandParser],
                       argv: list[str]) -> tuple[CommandParser, argparse.Namespace]:
    """Parse ``argv`` with the parser ``build()`` makes, applying the rule above.

    Args:
        build: makes the ``vdc-lab`` parser (called twice: the second parse
            tells where each option stood).
        argv: the arguments after the program name.
    """
    parser = build()
    args = parser.parse_args(argv)
    if getattr(args, parser.command_dest or "", None) is None and "serve" in parser.commands:
        argv = [*argv, "serve"]  # vdc-lab alone serves
        args = parser.parse_args(argv)
    given = _given(build, argv)
    chain, p = [], parser
    while p.commands and getattr(args, p.command_dest, None) is not None:
        name = getattr(args, p.command_dest)
        p = p.commands[name]
        chain.append((name, p))
    command = " ".join(name for name, _ in chain)
    for top in _shared(parser):
        if _TOP + top.dest not in given:
            continue
        value = given[_TOP + top.dest]
        flag = top.option_strings[-1]
        own = next((a for _, sub in chain for a in sub.options
                    if set(a.option_strings) & set(top.option_strings)), None)
        if own is None:
            takers = sorted(" ".join(path) for path, sub in _walk(parser)
                            if any(set(a.option_strings) & set(top.option_strings)
                                   for a in sub.options))
            parser.error(f"{flag} does not apply to 'vdc-lab {command}' (it is an option of: "
                         f"{', '.join(takers)})")
        if own.dest in given and given[own.dest] != value:
            parser.error(f"{flag} given twice with different values: {value!r} before "
                         f"'{command}' and {given[own.dest]!r} after it")
        if own.choices is not None and value not in own.choices:
            parser.error(f"{flag} {value!r} does not apply to 'vdc-lab {command}' (choose from "
                         f"{', '.join(map(str, own.choices))})")
        setattr(args, own.dest, value)
    return parser, args


__all__ = ["CommandParser", "parse_command_line"]
