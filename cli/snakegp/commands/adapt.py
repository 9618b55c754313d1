"""`snakegp adapt`: adaptation of the damaged Snakebot with G against G* (paper §3.3),
and G*+ (G* learned online) beyond the paper."""

from __future__ import annotations

from pathlib import Path

import click

from snakebot.errors import DamageError
from snakegp.options import (
    BNF_OPTION,
    check_resume_flags,
    experiment_options,
    old_spelling,
    overrides,
    parse_arms,
    parse_int_list,
    parse_segments,
    resume_command,
    run_with_progress,
    set_resume_hint,
)


@click.command()
@click.option(
    "--from",
    "healthy",
    required=True,
    type=click.Path(path_type=Path),
    help="The healthy evolve experiment directory.",
)
@click.option(
    "--damaged",
    metavar="N,N,...",
    help="Damage levels: numbers of damaged segments, 0 the control: the healthy body "
    "(adaptation.damage_levels).",
)
@click.option(
    "--segments", metavar="S,S,...", help="Choose the damaged segments by hand (one damage level)."
)
@click.option(
    "--gstar",
    "grammar_path",
    type=click.Path(dir_okay=False, path_type=Path),
    metavar="FILE.json",
    help="The learned grammar G* (default: grammar.json in the --from directory); the "
    "grammar file of the programs is --grammar-file.",
)
@old_spelling(
    "--grammar", "--gstar", "grammar_path", type=click.Path(dir_okay=False, path_type=Path)
)
@BNF_OPTION
@click.option(
    "--arms",
    "grammars",
    metavar="G,G*,G*+",
    help="The arms of the sweep (adaptation.arms): G, G* (the paper's) and G*+ (G* "
    "learned online).",
)
@old_spelling("--grammars", "--arms", "grammars")
@click.option(
    "--allow-partial",
    is_flag=True,
    help="Accept a healthy experiment with unfinished runs (the champions of the finished ones).",
)
@experiment_options
@click.option("--runs", type=int, help="Runs per damage level and arm (adaptation.runs).")
@click.option("--population", type=int, help="Population size (adaptation.population).")
@click.option("--generations", type=int, help="Generations (adaptation.max_generations).")
@click.option(
    "--other-physics",
    is_flag=True,
    help="Adapt under a physics or fidelity other than the --from experiment's (Fh is "
    "re-measured under it).",
)
def adapt(
    healthy,
    damaged,
    segments,
    grammar_path,
    bnf,
    grammars,
    allow_partial,
    config_path,
    out,
    seed,
    workers,
    resume,
    force,
    quiet,
    sets,
    parallel_runs,
    dask,
    runs,
    population,
    generations,
    other_physics,
) -> None:
    """Adapt the healthy best-of-run gaits to damaged bodies, with G and with G* (and,
    with --arms, G*+: G* learned online).

    The settings are the --from experiment's own (its config.yaml), with what --config,
    --set and the options change on top; a physics or fidelity other than the healthy
    experiment's is an error unless --other-physics is given."""
    from snakebot.experiments.adapt import level_damage, run_adapt, started_damage, sweep_size
    from snakebot.report import build_report
    from snakebot.report.adapt import extension_table, recovery_table, sweep_stats
    from snakebot.store.directory import default_out
    from snakegp.render import print_adapt_summary

    check_resume_flags(resume, force, out)
    levels = parse_int_list(damaged, "--damaged", distinct=True, once="each level is run once")
    extra = overrides(
        seed=seed,
        workers=workers,
        parallel_runs=parallel_runs,
        grammar_file=bnf,
        **{
            "adaptation.population": population,
            "adaptation.runs": runs,
            "adaptation.max_generations": generations,
            "adaptation.damage_levels": list(levels) or None,
            "adaptation.arms": parse_arms(grammars),
        },
    )
    from snakebot.experiments.configs import inherited_config

    config, note = inherited_config(healthy, config_path, out, resume, extra, sets)
    if note is not None:
        click.echo(note)
    if segments is not None:
        chosen = parse_segments(segments, config.physics)
        if len(config.adaptation.damage_levels) != 1 or (levels and levels[0] != len(chosen)):
            raise DamageError(
                "--segments chooses the segments of one damage level: give "
                f"--damaged {len(chosen)} or leave --damaged out"
            )
        damage = {len(chosen): chosen}
    else:
        damage = level_damage(config)
        if resume:  # the segments the sweep was started with, chosen by hand or not
            damage = started_damage(out) or damage
    for level, chosen_segments in damage.items():
        click.echo(
            f"damage {level}: segments {', '.join(map(str, chosen_segments))}"
            if chosen_segments
            else f"damage {level}: none, the control (the healthy body)"
        )
    out = out or default_out("adapt")
    interruption = set_resume_hint(
        resume_command("adapt", out, "--from", str(healthy)), out, replacing=force
    )
    total_runs = sweep_size(config, len(damage))
    exp = run_with_progress(
        config.workers,
        dask,
        total_runs,
        config.adaptation.max_generations,
        quiet,
        lambda executor, on_generation: run_adapt(
            config,
            healthy,
            out,
            executor,
            damage,
            grammar_path,
            resume=resume,
            force=force,
            on_generation=on_generation,
            other_physics=other_physics,
            allow_partial=allow_partial,
            interruption=interruption,
        ),
    )
    with exp:
        stats = sweep_stats(exp)  # once: the report and the console's tables share it
        summary = build_report(exp, stats)
        beyond = extension_table(stats.levels)
        print_adapt_summary(
            recovery_table(stats.levels, stats.fh), summary, out, [beyond] if beyond else []
        )
