/*
 * params.c - default parameters and their validation.
 *
 * The defaults are the ones documented next to each field of ElParams in elastica.h.
 * Validation checks every field, whatever the chosen mode, so that a parameter block that
 * passes is valid for every later change of mode.
 */
#include "internal.h"

#include <math.h>

void el_params_default(ElParams *params)
{
  if (params == NULL) {
    return;
  }
  params->laplacian = EL_LAPLACIAN_COTAN;
  params->energy = EL_ENERGY_BENDING;
  params->stretch = 1.0;
  params->bend = 1.0;
  params->constraint = EL_CONSTRAINT_HARD;
  params->soft_strength = 1.0e3;
  params->solver = EL_SOLVER_DIRECT;
  params->tolerance = 1.0e-5;
  params->max_iterations = 50;
  params->allow_fallback = 1;
  params->detail = EL_DETAIL_NONE;
  params->detail_iterations = 10;
  params->detail_tolerance = 1.0e-3;
  params->detail_strength = 100.0;
  params->rotation_smoothing = 1.0;
  params->detail_start = EL_DETAIL_START_IDENTITY;
  params->preserve_volume = 0;
  params->progress = NULL;
  params->progress_user = NULL;
}

ElStatus el_validate_params(const ElParams *params, ElError *err)
{
  if (params == NULL) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "no parameters were given (params is NULL); call el_params_default "
                        "first");
  }
  if ((int)params->laplacian < 0 || (int)params->laplacian >= EL_LAPLACIAN_COUNT) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "unknown Laplacian type %d; use a value from 0 to %d",
                        (int)params->laplacian,
                        EL_LAPLACIAN_COUNT - 1);
  }
  if ((int)params->energy < EL_ENERGY_MEMBRANE ||
      (int)params->energy > EL_ENERGY_TOTAL_CURVATURE) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "unknown energy type %d; use membrane (0), bending (1), combined (2) "
                        "or total curvature (3)",
                        (int)params->energy);
  }
  if (!isfinite(params->stretch) || params->stretch < 0.0) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "stretch weight %g is invalid; it must be a finite number >= 0",
                        params->stretch);
  }
  if (!isfinite(params->bend) || params->bend < 0.0) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "bend weight %g is invalid; it must be a finite number >= 0",
                        params->bend);
  }
  if (params->energy == EL_ENERGY_COMBINED && !(params->stretch + params->bend > 0.0)) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "the combined energy needs stretch + bend > 0 (both are 0); raise "
                        "one of them");
  }
  if ((int)params->constraint != EL_CONSTRAINT_HARD &&
      (int)params->constraint != EL_CONSTRAINT_SOFT) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "unknown constraint mode %d; use hard (0) or soft (1)",
                        (int)params->constraint);
  }
  if (!isfinite(params->soft_strength) || !(params->soft_strength > 0.0)) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "soft constraint strength %g is invalid; it must be a finite "
                        "number > 0",
                        params->soft_strength);
  }
  if ((int)params->solver != EL_SOLVER_DIRECT && (int)params->solver != EL_SOLVER_ITERATIVE) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "unknown solver %d; use direct (0) or iterative (1)",
                        (int)params->solver);
  }
  if (!isfinite(params->tolerance) || !(params->tolerance > 0.0) || !(params->tolerance < 1.0)) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "solver tolerance %g is invalid; it must be > 0 and < 1 "
                        "(e.g. 1e-5)",
                        params->tolerance);
  }
  if (params->max_iterations < 1) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "maximum iterations %d is invalid; it must be at least 1",
                        params->max_iterations);
  }
  if ((int)params->detail < 0 || (int)params->detail >= EL_DETAIL_COUNT) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "unknown detail mode %d; use none (0), DEND (1), ARAP (2) or SR-ARAP (3)",
                        (int)params->detail);
  }
  if (params->detail_iterations < 1) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "detail iterations %d is invalid; it must be at least 1",
                        params->detail_iterations);
  }
  if (!isfinite(params->detail_tolerance) || !(params->detail_tolerance > 0.0)) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "detail tolerance %g is invalid; it must be a finite number > 0",
                        params->detail_tolerance);
  }
  if (!isfinite(params->detail_strength) || !(params->detail_strength > 0.0)) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "detail strength %g is invalid; it must be a finite number > 0",
                        params->detail_strength);
  }
  if (!isfinite(params->rotation_smoothing) || !(params->rotation_smoothing >= 0.0)) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "rotation smoothing %g is invalid; it must be a finite number >= 0",
                        params->rotation_smoothing);
  }
  if ((int)params->detail_start < 0 || (int)params->detail_start >= EL_DETAIL_START_COUNT) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "detail start %d is invalid; it must be %d (identity) or %d (linear)",
                        (int)params->detail_start,
                        EL_DETAIL_START_IDENTITY,
                        EL_DETAIL_START_LINEAR);
  }
  if (params->preserve_volume != 0 && params->preserve_volume != 1) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "preserve volume %d is invalid; it must be 0 (off) or 1 (on)",
                        params->preserve_volume);
  }
  if (params->preserve_volume && params->detail == EL_DETAIL_NONE) {
    return el_error_set(err,
                        EL_ERR_INVALID_ARGUMENT,
                        "preserve volume works with a detail mode (DEND, ARAP or SR-ARAP), not "
                        "with detail none");
  }
  el_error_clear(err);
  return EL_OK;
}
