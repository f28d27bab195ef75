"""The table of degrees of freedom, hinges and commands, and the modules that read it."""

import numpy as np
import pytest

from gustfmu.gust_csv import OPTIONAL
from gustfmu_contract.section import reference_inputs, section_interface
from gustfmu_physics.dof import (DEGREES_OF_FREEDOM, FLAP, FLAP_COMMAND, GUST_INPUT, check_complete,
                                 degrees_of_freedom, dof_index, input_names)
from gustfmu_physics.freeplay import FreeplayStepper, hinge_force_column
from gustfmu_physics.gla import COMMAND
from gustfmu_physics.model import INPUT_INFO, OUTPUT_INFO, STATE_INFO, build_model
from gustfmu_physics.parameters import DOF_CHOICES, ModelOptions, SectionParameters


@pytest.mark.parametrize("n", DOF_CHOICES)
def test_the_model_is_named_and_ordered_by_the_table(n):
    model = build_model(options=ModelOptions(dof=n))
    dofs = degrees_of_freedom(n)
    assert model.input_names == input_names(n) == (GUST_INPUT, *(d.command.name for d in dofs if d.command))
    assert model.state_names[: 2 * n] == tuple(d.name for d in dofs) + tuple(d.rate for d in dofs)
    assert model.output_names == (tuple(d.name for d in dofs) + tuple(d.rate for d in dofs) + ("h_ddot",)
                                  + tuple(d.load for d in dofs))
    assert model.energy_names == tuple(d.energy for d in dofs)
    for name in model.output_names + model.energy_names:
        assert name in OUTPUT_INFO
    for d in dofs:
        assert OUTPUT_INFO[d.name][0] == STATE_INFO[d.name][0] == d.unit
        assert STATE_INFO[d.rate][1] == d.acceleration_unit
        if d.command:
            assert INPUT_INFO[d.command.name] == (d.command.unit, d.command.description)


@pytest.mark.parametrize("n", DOF_CHOICES)
def test_each_command_moves_its_own_hinge_spring_only(n):
    """A command enters its degree of freedom's spring deflection (D_d = -1) and its generalised force
    K_i (B of the rate rows = M^-1 K_i e_i); nothing else."""
    params = SectionParameters()
    model = build_model(params, ModelOptions(dof=n))
    k, C_d, D_d = model.spring_deflections()
    K = np.diag(params.structural_stiffness_matrix())
    for j, name in enumerate(model.input_names[1:], start=1):
        i = next(i for i, d in enumerate(degrees_of_freedom(n)) if d.command and d.command.name == name)
        expected = np.zeros(n)
        expected[i] = -1.0
        assert np.array_equal(D_d[:, j], expected)
        assert model.B[n : 2 * n, j] == pytest.approx(np.linalg.solve(model.M, -K[i] * expected), rel=1e-14)
    assert np.array_equal(D_d[:, 0], np.zeros(n))


def test_the_flap_is_the_hinge_of_the_freeplay_the_gla_and_the_files():
    model = build_model()
    i = dof_index(FLAP)
    assert FLAP.command is FLAP_COMMAND and COMMAND == FLAP_COMMAND.name
    stepper = FreeplayStepper(model, 0.01)
    assert stepper.k == model.params.structural_stiffness_matrix()[i, i]
    assert np.array_equal(stepper.c, np.eye(model.n_states)[i])
    assert stepper.du[model.input_names.index(FLAP_COMMAND.name)] == -1.0
    assert OPTIONAL == input_names(len(DEGREES_OF_FREEDOM))[1:]
    _, inputs = reference_inputs()
    assert tuple(inputs) == input_names(len(DEGREES_OF_FREEDOM)) and np.ptp(inputs[FLAP_COMMAND.name]) > 0


def test_what_needs_every_degree_of_freedom_says_so():
    check_complete(len(DEGREES_OF_FREEDOM), "the FMU")
    with pytest.raises(ValueError, match=r"`dof` = 2 is not allowed for the FMU: it must be 3, its outputs include "
                                         r"beta and M_beta"):
        section_interface(build_model(options=ModelOptions(dof=2)))
    with pytest.raises(ValueError, match=r"freeplay needs the section with the control surface beta and its input "
                                         r"beta_c \(`dof` >= 3\)"):
        hinge_force_column(build_model(options=ModelOptions(dof=2)))
    with pytest.raises(ValueError, match=r"`dof` = 4 is not allowed: it must be 2 or 3"):
        ModelOptions(dof=4)  # type: ignore[arg-type]
