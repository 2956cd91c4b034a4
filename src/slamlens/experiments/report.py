"""What every experiment writes beside its numbers: provenance, the quick-mode caption, sizes used."""

from slamlens.experiments.tables import provenance


def made_by(options, seeds, records=()):
    """The table's provenance; ``records`` (RunRecords) tell which commit made each run, cached ones included."""
    return provenance(seeds, options.command, [r.commit for r in records if r.status != "error"])


def size_notes(options, **sizes):
    """Caption lines: the sizes the experiment ran with, and a loud mark when it is a quick reproduction."""
    text = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in sizes.items())
    notes = [f"sizes: {text}"]
    if options.quick:
        notes.insert(0, "QUICK reproduction (--quick): few runs, short streams, few landmarks, a subset of the "
                        "inputs; a smoke test of the pipeline, not comparable with the paper")  # fmt: skip
    return notes
