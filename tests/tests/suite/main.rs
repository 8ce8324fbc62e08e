//! The integration tests of resodrive, one module per former test file, in one binary.
//!
//! One binary instead of one per file: each binary links the whole workspace (rapier3d,
//! mcap, …) with thin LTO, and ~60 such links were most of the CI time. Run one file's tests
//! with `cargo test --release --test suite <module>::`, e.g. `perf_dispatch::`.

// The `*_no_alloc` tests count allocations; the counter is per thread (alloc_support), so
// the other tests running beside them do not disturb the count.
#[global_allocator]
static GLOBAL: alloc_support::Counting = alloc_support::Counting;

// Helpers shared by the test modules.
mod alloc_support;
mod common;
mod friction_reference;
mod inertia_support;
mod motor_support;
mod perf_support;
mod record_support;
mod records_cli_support;
mod stack_support;
mod sweep_support;

// The tests.
mod axis_ramps;
mod cli_errors;
mod cli_run;
mod control_adaptive_pid;
mod control_lugre_compensated;
mod control_pid;
mod drive_dsdf;
mod drive_evaluator_error_bound;
mod drive_single_source;
mod drive_two_source_phase;
mod examples_run;
mod friction_coulomb_constant_force;
mod friction_dahl_loop;
mod friction_load;
mod friction_lugre_breakaway;
mod friction_lugre_frictional_lag;
mod friction_lugre_presliding;
mod friction_lugre_steady_state;
mod friction_lugre_stick_slip;
mod friction_presliding_stiffness;
mod friction_properties;
mod golden_outputs;
mod inertia_closed_loop;
mod inertia_frequency;
mod inertia_sawtooth;
mod inertia_step;
mod input_bounds;
mod input_fuzz;
mod motor_breakaway;
mod motor_config;
mod motor_modes;
mod motor_reference;
mod motor_rocking;
mod motor_stepping;
mod motor_texture;
mod motor_tip;
mod motor_waveshape;
mod perf_batch;
mod perf_dispatch;
mod perf_no_alloc;
mod plugins_every;
mod record_csv;
mod record_determinism;
mod record_mcap;
mod record_python;
mod record_schemas;
mod record_tee;
mod record_wav;
mod records_cli_bad_input;
mod records_cli_files;
mod records_cli_hardening;
mod records_cli_python;
mod records_cli_sigint;
mod reproduce_claims;
mod reproduce_cli;
mod reproduce_compare;
mod serve_foxglove;
mod serve_pipython;
mod serve_robustness;
mod stack_bad_input;
mod stack_carried_mass;
mod stack_hard_stop;
mod stack_inclined;
mod stack_no_alloc;
mod stack_non_orthogonality;
mod stack_rapier_multibody;
mod stack_reaction_load;
mod stack_rotary;
mod stack_single_axis;
mod stage_compose;
mod stage_errors;
mod stage_schema;
mod sweep_bad_input;
mod sweep_failures;
mod sweep_merge_checks;
mod sweep_plan;
mod sweep_resume;
mod sweep_shards;
mod sweep_slurm;
mod trajectory_metrics;
