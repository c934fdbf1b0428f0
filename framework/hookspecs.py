"""Every hook a hydrosph plugin can implement. This module is the plugin manual.

A plugin is any module or object with functions decorated by ``hydrosph.hookimpl``; a
third-party package exposes it through the ``hydrosph`` entry-point group::

    [project.entry-points.hydrosph]
    my_terms = "my_package.terms"

Registration hooks receive a :class:`hydrosph.registry.Registry`; a name registered twice (by
the same or another plugin) is an error, never a silent override.
"""

import pluggy

hookspec = pluggy.HookspecMarker("hydrosph")


@hookspec
def hydrosph_register_terms(registry):
    """Register force terms and correctors.

    :param registry: call ``registry.add_term(TermClass)`` for each
        :class:`hydrosph.terms.PairTerm` / :class:`hydrosph.terms.ParticleTerm` subclass.
        The term's ``name`` becomes its YAML key under ``terms:``.
    """


@hookspec
def hydrosph_register_materials(registry):
    """Register material models.

    :param registry: call ``registry.add_material(MaterialClass)``; the class's ``type`` is the
        YAML tag under ``materials.<name>.type``.
    """


@hookspec
def hydrosph_register_cases(registry):
    """Register cases (particle generators for a named geometry).

    :param registry: call ``registry.add_case(CaseClass)``; the class's ``type`` is the YAML tag
        of ``case.type``.
    """


@hookspec
def hydrosph_register_kernels(registry):
    """Register smoothing kernels.

    :param registry: call ``registry.add_kernel(KernelClass)``; ``kernel.type`` selects one.
    """


@hookspec
def hydrosph_register_integrators(registry):
    """Register time integrators.

    :param registry: call ``registry.add_integrator(IntegratorClass)``; ``time.integrator``
        selects one.
    """


@hookspec
def hydrosph_run_start(simulation):
    """Called once after set-up, before the first step.

    :param simulation: the :class:`hydrosph.runs.simulation.Simulation` (particles, plan, config).
    """


@hookspec
def hydrosph_step_end(simulation, step, time):
    """Called after every completed time step. Keep it cheap: it runs 10^5 times.

    :param simulation: the running :class:`hydrosph.runs.simulation.Simulation`.
    :param step: number of completed steps.
    :param time: simulated time after the step [s].
    """


@hookspec
def hydrosph_output_written(simulation, path, time):
    """Called after an output frame has been written and flushed to disk.

    :param simulation: the running simulation.
    :param path: the file being written (``pathlib.Path``): ``OUT.partial`` while the run
        goes; it is renamed to ``OUT`` when the run completes. Another process can read it
        while the run goes (:func:`hydrosph.open_run` trims it to the frames written).
    :param time: simulated time of the frame [s].
    """


@hookspec
def hydrosph_run_end(simulation, path, status):
    """Called once when a run stops.

    :param simulation: the simulation.
    :param path: where the results are: ``OUT`` when the run completed, else ``OUT.partial``
        (a failed or interrupted run never replaces an earlier ``OUT``).
    :param status: ``"completed"``, ``"failed"`` or ``"interrupted"``.
    """
