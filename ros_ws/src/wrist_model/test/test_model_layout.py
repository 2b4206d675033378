"""The package stays readable in pieces (issue 11): no module of wrist_model reaches 450 lines."""

from pathlib import Path

import wrist_model

LIMIT = 450


def test_every_module_is_under_450_lines():
    package = Path(wrist_model.__file__).parent
    sizes = {path.name: len(path.read_text().splitlines()) for path in package.glob("*.py")}
    assert len(sizes) > 20  # the package's modules were found
    largest = sorted(sizes.items(), key=lambda item: -item[1])[:3]
    assert largest[0][1] < LIMIT, f"the largest modules: {largest}"
