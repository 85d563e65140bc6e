"""The README's set-up and Commands sections do what a new user will literally type."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def code_blocks(text: str) -> list[str]:
    return re.findall(r"```bash\n(.*?)```", text, flags=re.S)


def section(title: str) -> str:
    return README.split(f"## {title}\n", 1)[1].split("\n## ", 1)[0]


class TestReadme:
    def test_the_commands_say_how_to_reach_the_venvs_dragcell(self):
        commands = section("Commands")
        block = code_blocks(commands)[0]
        lines = [
            ln.strip() for ln in block.splitlines() if ln.strip() and not ln.strip().startswith("#")
        ]
        assert lines[0] == "source .venv/bin/activate"
        assert "source .venv/bin/activate" in commands.split("```bash")[0]  # said in words
        assert lines[1].startswith("dragcell ")

    def test_the_set_up_commands_stay_the_two_the_ci_runs(self):
        first = code_blocks(README)[0].splitlines()
        assert first == [
            "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/dragcell demo",
            "python3 -m venv .venv && .venv/bin/pip install -e '.[test]' && "
            ".venv/bin/python -m pytest",
        ]

    def test_every_debian_package_the_ci_installs_is_named(self):
        ci = (ROOT / ".ci" / "run").read_text()
        packages = set(re.findall(r"apt-get install -y ([a-z0-9.+-]+)", ci))
        assert packages == {"chromium", "strace"}
        head = README.split("## Commands", 1)[0]
        for name in packages:
            assert f"`{name}`" in head, name

    def test_every_command_shown_exists(self):
        from dragcell.cli import build_parser

        names = set(
            re.findall(
                r"^dragcell ([a-z-]+)",
                "\n".join(
                    ln.strip() for b in code_blocks(section("Commands")) for ln in b.splitlines()
                ),
                flags=re.M,
            )
        )
        known = set(build_parser()._subparsers._group_actions[0].choices)
        assert names and names <= known, names - known
