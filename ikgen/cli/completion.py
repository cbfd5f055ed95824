"""``ikgen completion bash|zsh``: a shell completion script, made from the argument parser itself.

It completes the commands, each command's options, the values of options with choices
(``--lang``, ``--backend``, ``--real`` ...), built-in robot names and file names for ROBOT, and
file names after options that take a path. zsh runs the bash script through ``bashcompinit``.
"""

from __future__ import annotations

import argparse
import shlex

from ..robot.robotfile import builtin_names
from .args import command


# the options whose value is a file or directory
PATH_OPTIONS = ("--out", "--path", "--plot", "--calibration")


def add_completion(sub) -> None:
    """Register ``ikgen completion``."""
    p = command(sub, "completion", _cmd_completion, "print a shell completion script",
                "Print the completion script for bash or zsh. Load it in the current shell with "
                "'eval \"$(ikgen completion bash)\"' (zsh: ... completion zsh), or add that line to "
                "~/.bashrc or ~/.zshrc.", robot=False)
    p.add_argument("shell", choices=["bash", "zsh"], help="the shell to complete in")


def _commands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def bash_script(parser: argparse.ArgumentParser) -> str:
    """The bash completion function for ``parser`` (``ikgen``'s) and its ``complete`` line."""
    commands = _commands(parser)
    cases, choices = [], {}
    for name, p in commands.items():
        flags = [f for a in p._actions for f in a.option_strings]
        # a positional with choices (completion's shell) completes those; ROBOT, robots and files
        words = [str(c) for a in p._actions if not a.option_strings and a.choices for c in a.choices]
        pos = f"pos={shlex.quote(' '.join(words))}" if words else "pos=\"$robots\""
        cases.append(f"        {name}) opts={shlex.quote(' '.join(flags))}; {pos} ;;")
        for a in p._actions:
            for f in a.option_strings if a.choices else ():
                choices.setdefault(f, set()).update(map(str, a.choices))
    value_cases = [f"        {flag}) COMPREPLY=($(compgen -W {shlex.quote(' '.join(sorted(words)))} -- \"$cur\"));"
                   " return ;;" for flag, words in sorted(choices.items())]
    value_cases += [f"        {flag}) COMPREPLY=($(compgen -f -- \"$cur\")); return ;;" for flag in PATH_OPTIONS]
    robots = " ".join(builtin_names())
    return "\n".join([
        "# ikgen completion for bash (eval \"$(ikgen completion bash)\")",
        "_ikgen() {",
        "    local cur prev cmd opts pos robots",
        "    cur=\"${COMP_WORDS[COMP_CWORD]}\"",
        "    prev=\"${COMP_WORDS[COMP_CWORD-1]}\"",
        "    if [ \"$COMP_CWORD\" -eq 1 ]; then",
        f"        COMPREPLY=($(compgen -W {shlex.quote(' '.join(commands) + ' --help --version')} -- \"$cur\"))",
        "        return",
        "    fi",
        "    cmd=\"${COMP_WORDS[1]}\"",
        "    opts=\"\"",
        f"    robots={shlex.quote(robots)}",
        "    pos=\"$robots\"",
        "    case \"$cmd\" in",
        *cases,
        "    esac",
        "    case \"$prev\" in",
        *value_cases,
        "    esac",
        "    if [[ \"$cur\" == -* ]]; then",
        "        COMPREPLY=($(compgen -W \"$opts\" -- \"$cur\"))",
        "    else",
        "        COMPREPLY=($(compgen -W \"$pos\" -- \"$cur\"))",
        "        [ \"$pos\" = \"$robots\" ] && COMPREPLY+=($(compgen -f -- \"$cur\"))",
        "    fi",
        "}",
        "complete -o filenames -F _ikgen ikgen",
        "",
    ])


def _cmd_completion(args: argparse.Namespace) -> int:
    from . import build_parser

    script = bash_script(build_parser())
    if args.shell == "zsh":
        script = ("# ikgen completion for zsh (eval \"$(ikgen completion zsh)\"): the bash one, through bashcompinit\n"
                  "autoload -U +X bashcompinit && bashcompinit\n" + script)
    print(script, end="")
    return 0
