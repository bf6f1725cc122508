#!/usr/bin/env python3
"""Publishes a full experiment run as docs/experiments/NAME.md.

    scripts/experiment-docs.py horde-experiments/NAME [NAME]

Copies DIR/report.md with its PNG figures (into docs/images/experiments/NAME/)
and says which command produced it, so that a page in docs/ is always a real
run's report, not a retelling of one.
"""
import pathlib
import re
import shutil
import sys


def main() -> int:
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    run = pathlib.Path(sys.argv[1])
    name = sys.argv[2] if len(sys.argv) == 3 else run.name
    report = run / "report.md"
    if not report.is_file():
        print(f"{report}: no report.md (run `horde experiment {name}` first)", file=sys.stderr)
        return 1
    root = pathlib.Path(__file__).resolve().parent.parent
    images = root / "docs" / "images" / "experiments" / name
    if images.exists():
        shutil.rmtree(images)
    images.mkdir(parents=True)
    text = report.read_text()
    if "(quick mode)" in text:
        print(f"{report}: a quick run; publish a full one", file=sys.stderr)
        return 1

    def image(match: re.Match) -> str:
        alt, path = match.group(1), match.group(2)
        src = run / path
        if not src.is_file():
            return match.group(0)
        shutil.copy(src, images / src.name)
        size = src.stat().st_size
        if size > 150_000:
            print(f"warning: {src} is {size // 1000} kB", file=sys.stderr)
        return f"![{alt}](../images/experiments/{name}/{src.name})"

    text = re.sub(r"!\[([^\]]*)\]\(([^)\s]+\.png)\)", image, text)
    lines = text.split("\n", 1)
    header = (f"{lines[0]}\n\n*The report of a full run: `./build/horde experiment {name}` "
              f"(`--out DIR` writes it, with a CSV of every number, to DIR). "
              f"The findings beside the papers': [../experiments.md](../experiments.md).*\n")
    out = root / "docs" / "experiments" / f"{name}.md"
    out.write_text(header + (lines[1] if len(lines) > 1 else ""))
    print(f"{out}: {len(list(images.iterdir()))} figures")
    return 0


if __name__ == "__main__":
    sys.exit(main())
