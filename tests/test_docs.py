"""The repository carries its own documentation: nothing points outside it."""

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUTSIDE = ("../" + "shared", "DESIGN " + "§", "DESIGN" + ".md")


def test_no_file_refers_to_documents_outside_the_repository():
    found = []
    for path in REPO.rglob("*"):
        if ".git" in path.parts or not path.is_file() or path.suffix not in (".py", ".md", ".toml", ".txt", ""):
            continue
        text = path.read_text(errors="ignore")
        found += [f"{path.relative_to(REPO)}: {ref}" for ref in OUTSIDE if ref in text]
    assert not found, found


def test_the_readme_links_the_design_notes():
    assert "docs/design.md" in (REPO / "README.md").read_text()
    assert (REPO / "docs" / "design.md").is_file()
