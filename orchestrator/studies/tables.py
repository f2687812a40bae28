"""The two ways the studies print a table of text cells: Markdown for their reports, and
aligned columns for the terminal."""


def markdown_table(header: list[str], rows: list[list]) -> list[str]:
    """The lines of a Markdown table; a `|` inside a cell is escaped."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(str(cell).replace("|", "\\|") for cell in row) + " |"
                    for row in rows]


def aligned_text(rows: list[list[str]], free_last: bool = False) -> str:
    """The rows (the header first) right-aligned in columns, each line indented two spaces;
    with `free_last` the last column (a note) is not padded, and left out when empty."""
    aligned = len(rows[0]) - (1 if free_last else 0)
    widths = [max(len(row[i]) for row in rows) for i in range(aligned)]
    lines = []
    for row in rows:
        line = "  " + "  ".join(cell.rjust(width) for cell, width in zip(row, widths))
        if free_last and row[-1]:
            line += f"  {row[-1]}"
        lines.append(line)
    return "\n".join(lines)
