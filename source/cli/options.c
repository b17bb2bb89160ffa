/*
 * options.c - option words and their values; engine, selection and transform options,
 * each value checked where it is parsed (see cli.h).
 */
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* Next option; returns its name (without the value) or NULL at the end. Positional words
 * are returned as-is. */
const char *cli_args_next(CliArgs *a)
{
  if (a->i >= a->argc)
    return NULL;
  const char *s = a->argv[a->i++];
  a->inl = NULL;
  if (s[0] == '-' && s[1] == '-') {
    const char *eq = strchr(s, '=');
    if (eq && (size_t)(eq - s) < sizeof(a->name)) {
      memcpy(a->name, s, (size_t)(eq - s));
      a->name[eq - s] = '\0';
      a->inl = eq + 1;
      a->opt = a->name;
      return a->name;
    }
  }
  a->opt = s;
  return s;
}

const char *cli_args_value(CliArgs *a, int *bad)
{
  if (a->inl)
    return a->inl;
  if (a->i >= a->argc) {
    cli_fail(CLI_EXIT_USAGE, "option %s needs a value (see elastica --help)", a->opt);
    *bad = 1;
    return "";
  }
  return a->argv[a->i++];
}

int cli_parse_double_opt(const char *opt, const char *s, double *r)
{
  return cli_parse_range_opt(opt, s, -HUGE_VAL, 0, HUGE_VAL, 0, r);
}

int cli_parse_range_opt(
    const char *opt, const char *s, double lo, int lo_open, double hi, int hi_open, double *r)
{
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (end == s || *end || !isfinite(v))
    return cli_fail(CLI_EXIT_USAGE, "option %s: \"%s\" is not a finite number", opt, s);
  if (v < lo || v > hi || (lo_open && v == lo) || (hi_open && v == hi)) {
    char range[96];
    if (isfinite(lo) && isfinite(hi))
      snprintf(range,
               sizeof(range),
               "%s %g and %s %g",
               lo_open ? ">" : ">=",
               lo,
               hi_open ? "<" : "<=",
               hi);
    else if (isfinite(lo))
      snprintf(range, sizeof(range), "%s %g", lo_open ? ">" : ">=", lo);
    else
      snprintf(range, sizeof(range), "%s %g", hi_open ? "<" : "<=", hi);
    return cli_fail(CLI_EXIT_USAGE, "option %s: %s is out of range (must be %s)", opt, s, range);
  }
  *r = v;
  return 0;
}

int cli_parse_int_opt(const char *opt, const char *s, long lo, long hi, int *r)
{
  char *end;
  errno = 0;
  long v = strtol(s, &end, 10);
  if (end == s || *end || errno || v < lo || v > hi)
    return cli_fail(
        CLI_EXIT_USAGE, "option %s: \"%s\" must be an integer in [%ld, %ld]", opt, s, lo, hi);
  *r = (int)v;
  return 0;
}

int cli_parse_enum_opt(const char *opt, const char *s, const CliNames *names, int *r)
{
  for (const CliNames *n = names; n->name; n++)
    if (!strcmp(n->name, s)) {
      *r = n->value;
      return 0;
    }
  char list[256] = "";
  for (const CliNames *n = names; n->name; n++) {
    strncat(list, n->name, sizeof(list) - strlen(list) - 1);
    if (n[1].name)
      strncat(list, "|", sizeof(list) - strlen(list) - 1);
  }
  return cli_fail(CLI_EXIT_USAGE, "option %s: unknown value \"%s\" (expected %s)", opt, s, list);
}

const CliNames cli_laplacian_names[] = {{"constant", EL_LAPLACIAN_CONSTANT},
                                        {"umbrella", EL_LAPLACIAN_UMBRELLA},
                                        {"fujiwara", EL_LAPLACIAN_FUJIWARA},
                                        {"cotan-voronoi", EL_LAPLACIAN_COTAN_VORONOI},
                                        {"mean-value", EL_LAPLACIAN_MEAN_VALUE},
                                        {"cotan", EL_LAPLACIAN_COTAN},
                                        {NULL, 0}};
const CliNames cli_energy_names[] = {{"membrane", EL_ENERGY_MEMBRANE},
                                     {"bending", EL_ENERGY_BENDING},
                                     {"combined", EL_ENERGY_COMBINED},
                                     {"total-curvature", EL_ENERGY_TOTAL_CURVATURE},
                                     {NULL, 0}};
const CliNames cli_constraint_names[] = {
    {"hard", EL_CONSTRAINT_HARD}, {"soft", EL_CONSTRAINT_SOFT}, {NULL, 0}};
const CliNames cli_solver_names[] = {
    {"direct", EL_SOLVER_DIRECT}, {"iterative", EL_SOLVER_ITERATIVE}, {NULL, 0}};
const CliNames cli_detail_names[] = {{"none", EL_DETAIL_NONE},
                                     {"dend", EL_DETAIL_DEND},
                                     {"arap", EL_DETAIL_ARAP},
                                     {"sr-arap", EL_DETAIL_SR_ARAP},
                                     {NULL, 0}};
const CliNames cli_detail_start_names[] = {
    {"identity", EL_DETAIL_START_IDENTITY}, {"linear", EL_DETAIL_START_LINEAR}, {NULL, 0}};

const char *cli_enum_name(const CliNames *names, int v)
{
  for (const CliNames *n = names; n->name; n++)
    if (n->value == v)
      return n->name;
  return "?";
}

/* The engine options: each sets one ElParams field, checked against the range that
 * el_bind accepts (params.c), so that a bad value is a usage error here. */
typedef enum OptKind { OPT_ENUM, OPT_REAL, OPT_INT, OPT_CLEAR, OPT_SET } OptKind;
typedef struct EngineOpt {
  const char *name;
  OptKind kind;
  size_t offset; /* of the ElParams field (an int-sized enum, double or int) */
  const CliNames *names;
  double lo, hi; /* OPT_REAL, OPT_INT */
  int lo_open, hi_open;
} EngineOpt;

_Static_assert(sizeof(ElLaplacian) == sizeof(int) && sizeof(ElEnergy) == sizeof(int) &&
                   sizeof(ElConstraintMode) == sizeof(int) && sizeof(ElSolver) == sizeof(int) &&
                   sizeof(ElDetail) == sizeof(int) && sizeof(ElDetailStart) == sizeof(int),
               "engine enums are stored as int");

#define FIELD(f) offsetof(ElParams, f)
static const EngineOpt engine_opts[] = {
    {"--laplacian", OPT_ENUM, FIELD(laplacian), cli_laplacian_names, 0, 0, 0, 0},
    {"--energy", OPT_ENUM, FIELD(energy), cli_energy_names, 0, 0, 0, 0},
    {"--stretch", OPT_REAL, FIELD(stretch), NULL, 0.0, HUGE_VAL, 0, 0},
    {"--bend", OPT_REAL, FIELD(bend), NULL, 0.0, HUGE_VAL, 0, 0},
    {"--constraint", OPT_ENUM, FIELD(constraint), cli_constraint_names, 0, 0, 0, 0},
    {"--soft-strength", OPT_REAL, FIELD(soft_strength), NULL, 0.0, HUGE_VAL, 1, 0},
    {"--solver", OPT_ENUM, FIELD(solver), cli_solver_names, 0, 0, 0, 0},
    {"--tolerance", OPT_REAL, FIELD(tolerance), NULL, 0.0, 1.0, 1, 1},
    {"--max-iterations", OPT_INT, FIELD(max_iterations), NULL, 1, 1e9, 0, 0},
    {"--no-fallback", OPT_CLEAR, FIELD(allow_fallback), NULL, 0, 0, 0, 0},
    {"--detail", OPT_ENUM, FIELD(detail), cli_detail_names, 0, 0, 0, 0},
    {"--detail-iterations", OPT_INT, FIELD(detail_iterations), NULL, 1, 1e9, 0, 0},
    {"--detail-tolerance", OPT_REAL, FIELD(detail_tolerance), NULL, 0.0, HUGE_VAL, 1, 0},
    {"--detail-strength", OPT_REAL, FIELD(detail_strength), NULL, 0.0, HUGE_VAL, 1, 0},
    {"--rotation-smoothing", OPT_REAL, FIELD(rotation_smoothing), NULL, 0.0, HUGE_VAL, 0, 0},
    {"--detail-start", OPT_ENUM, FIELD(detail_start), cli_detail_start_names, 0, 0, 0, 0},
    {"--preserve-volume", OPT_SET, FIELD(preserve_volume), NULL, 0, 0, 0, 0},
};
#undef FIELD

int cli_parse_engine_opt(CliArgs *a, const char *opt, ElParams *p, int *rc)
{
  const EngineOpt *o = NULL;
  for (size_t k = 0; k < sizeof(engine_opts) / sizeof(engine_opts[0]) && !o; k++)
    if (!strcmp(opt, engine_opts[k].name))
      o = &engine_opts[k];
  if (!o)
    return 0;
  char *field = (char *)p + o->offset;
  if (o->kind == OPT_CLEAR || o->kind == OPT_SET) {
    *(int *)field = o->kind == OPT_SET;
    return 1;
  }
  int bad = 0;
  const char *val = cli_args_value(a, &bad);
  if (bad) {
    *rc = CLI_EXIT_USAGE;
    return 1;
  }
  if (o->kind == OPT_ENUM)
    *rc = cli_parse_enum_opt(opt, val, o->names, (int *)field);
  else if (o->kind == OPT_INT)
    *rc = cli_parse_int_opt(opt, val, (long)o->lo, (long)o->hi, (int *)field);
  else
    *rc = cli_parse_range_opt(opt, val, o->lo, o->lo_open, o->hi, o->hi_open, (double *)field);
  return 1;
}

/* Selection options, collected and applied once the mesh is read. */
int cli_parse_selection_opt(CliArgs *a, const char *opt, CliSelOpts *s, int *rc)
{
  /* --fixed-indices / --handle-indices: aliases of --fixed / --handle (the Blender
   * regression tests' spelling). */
  if (!strcmp(opt, "--fixed-indices"))
    opt = "--fixed";
  if (!strcmp(opt, "--handle-indices"))
    opt = "--handle";
  const char **list = NULL;
  int *count = NULL;
  if (!strcmp(opt, "--fixed"))
    list = s->fixed_files, count = &s->num_fixed_files;
  else if (!strcmp(opt, "--handle"))
    list = s->handle_files, count = &s->num_handle_files;
  else if (!strcmp(opt, "--fixed-slab"))
    list = s->fixed_slabs, count = &s->num_fixed_slabs;
  else if (!strcmp(opt, "--handle-slab"))
    list = s->handle_slabs, count = &s->num_handle_slabs;
  else if (strcmp(opt, "--weights"))
    return 0;
  int bad = 0;
  const char *val = cli_args_value(a, &bad);
  if (bad)
    *rc = CLI_EXIT_USAGE;
  else if (!list)
    s->weights_file = val;
  else if (*count == CLI_MAX_SELECTIONS)
    *rc = cli_fail(CLI_EXIT_USAGE, "option %s given more than %d times", opt, CLI_MAX_SELECTIONS);
  else
    list[(*count)++] = val;
  return 1;
}

int cli_parse_transform_opt(CliArgs *a, const char *opt, CliTransform *t, int *rc)
{
  if (strcmp(opt, "--handle-matrix") && strcmp(opt, "--handle-matrix-file") &&
      strcmp(opt, "--rotate") && strcmp(opt, "--axis") && strcmp(opt, "--pivot") &&
      strcmp(opt, "--translate"))
    return 0;
  int bad = 0;
  const char *val = cli_args_value(a, &bad);
  char err[512];
  if (bad)
    *rc = CLI_EXIT_USAGE;
  else if (!strcmp(opt, "--handle-matrix")) {
    if (cli_parse_matrix(val, t->matrix, err, sizeof(err)))
      *rc = cli_fail(CLI_EXIT_USAGE, "%s", err);
    t->has_matrix = 1;
  }
  else if (!strcmp(opt, "--handle-matrix-file")) {
    int r = cli_read_matrix_file(val, t->matrix, err, sizeof(err));
    if (r)
      *rc = cli_fail_io(r, err);
    t->has_matrix = 1;
  }
  else if (!strcmp(opt, "--rotate")) {
    *rc = cli_parse_double_opt(opt, val, &t->degrees);
    t->has_rotation = 1;
  }
  else if (!strcmp(opt, "--axis")) {
    if (cli_parse_axis(val, t->axis))
      *rc = cli_fail(CLI_EXIT_USAGE,
                     "--axis: \"%s\" is not x|y|z|-x|-y|-z or AX,AY,AZ of length %g to %g",
                     val,
                     CLI_AXIS_MIN_LENGTH,
                     CLI_AXIS_MAX_LENGTH);
  }
  else {
    int piv = !strcmp(opt, "--pivot");
    if (cli_parse_vec3(val, piv ? t->pivot : t->translation))
      *rc = cli_fail(CLI_EXIT_USAGE, "%s: \"%s\" is not three finite numbers X,Y,Z", opt, val);
    if (piv)
      t->has_pivot = 1;
    else
      t->has_translation = 1;
  }
  return 1;
}
