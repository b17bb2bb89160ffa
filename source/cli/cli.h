/*
 * cli.h - what the files of the `elastica` command share: exit codes, messages, option
 * parsing, the selection, the deform run and the commands.
 *
 *   main.c        command dispatch
 *   help.c        the --help text (the tool's documentation)
 *   report.c      messages on stderr, exit codes, the clock
 *   options.c     option words and values, engine / selection / transform options
 *   roles.c       selection options -> vertex roles and weights; selection files
 *   run.c         one bind and its deform frames (deform and demo)
 *   cmd_*.c       one file per command (deform, demo, generate, info, measure)
 */
#ifndef ELASTICA_CLI_CLI_H
#define ELASTICA_CLI_CLI_H

#include <stdio.h>

#include "elastica.h"
#include "meshio.h"
#include "transform.h"

/* Exit codes, listed in `elastica --help` and docs/user-guide.md. */
enum {
  CLI_EXIT_OK = 0,
  CLI_EXIT_ENGINE = 1, /* the engine refused the mesh or the settings */
  CLI_EXIT_USAGE = 2,  /* bad command line */
  CLI_EXIT_FILE = 3,   /* a file cannot be read or written, or is malformed */
  CLI_EXIT_MEMORY = 4  /* out of memory */
};

/* ---- report.c ---- */
#if defined(__GNUC__)
#  define CLI_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#  define CLI_PRINTF(f, a)
#endif
void cli_set_quiet(int quiet);
/* "elastica: ..." on stderr unless quiet. */
void cli_report(const char *fmt, ...) CLI_PRINTF(1, 2);
/* "elastica: error: ..." on stderr; returns code. */
int cli_fail(int code, const char *fmt, ...) CLI_PRINTF(2, 3);
/* A file error from a reader or writer (clierr.h codes): the memory code for
 * CLI_ERR_MEMORY, the file code otherwise. Prints msg. */
int cli_fail_io(int reader_rc, const char *msg);
/* An engine status: the memory code for EL_ERR_NO_MEMORY, the engine code otherwise. */
int cli_engine_fail(const char *what, ElStatus st, const ElError *e);

/* ---- help.c ---- */
extern const char *cli_help_text;

/* ---- options.c ---- */
typedef struct CliArgs {
  int argc, i;
  char **argv;
  const char *opt; /* current option name */
  const char *inl; /* value given as --opt=value, or NULL */
  char name[128];  /* storage of opt for --opt=value */
} CliArgs;

/* Next word; returns the option name (without an =value) or NULL at the end. Positional
 * words are returned as they are. */
const char *cli_args_next(CliArgs *a);
/* The current option's value; sets *bad (and prints why) when there is none. */
const char *cli_args_value(CliArgs *a, int *bad);

/* Option values, each checked where it is parsed: 0, or CLI_EXIT_USAGE after a message. */
int cli_parse_double_opt(const char *opt, const char *s, double *r);
/* A finite number in [lo, hi]; lo_open / hi_open exclude the bound. */
int cli_parse_range_opt(
    const char *opt, const char *s, double lo, int lo_open, double hi, int hi_open, double *r);
int cli_parse_int_opt(const char *opt, const char *s, long lo, long hi, int *r);

typedef struct CliNames {
  const char *name;
  int value;
} CliNames;
int cli_parse_enum_opt(const char *opt, const char *s, const CliNames *names, int *r);
const char *cli_enum_name(const CliNames *names, int v);
extern const CliNames cli_laplacian_names[];
extern const CliNames cli_energy_names[];
extern const CliNames cli_constraint_names[];
extern const CliNames cli_solver_names[];
extern const CliNames cli_detail_names[];
extern const CliNames cli_detail_start_names[];

/* Each returns 1 if opt was one of its options (*rc set to an exit code on error), else 0. */
int cli_parse_engine_opt(CliArgs *a, const char *opt, ElParams *p, int *rc);

#define CLI_MAX_SELECTIONS 64
typedef struct CliSelOpts {
  const char *fixed_files[CLI_MAX_SELECTIONS];
  int num_fixed_files;
  const char *handle_files[CLI_MAX_SELECTIONS];
  int num_handle_files;
  const char *fixed_slabs[CLI_MAX_SELECTIONS];
  int num_fixed_slabs;
  const char *handle_slabs[CLI_MAX_SELECTIONS];
  int num_handle_slabs;
  const char *weights_file;
} CliSelOpts;
int cli_parse_selection_opt(CliArgs *a, const char *opt, CliSelOpts *s, int *rc);
int cli_parse_transform_opt(CliArgs *a, const char *opt, CliTransform *t, int *rc);

/* ---- roles.c ---- */
/* Roles of every vertex (and weights if a file is given: *r_weights malloc'd, else NULL);
 * r_counts[role] = how many. Returns 0 or an exit code after a message. */
int cli_apply_selection(const CliMesh *m,
                        const CliSelOpts *s,
                        unsigned char *roles,
                        double **r_weights,
                        int r_counts[3]);
/* The slab selection of a generated mesh as roles (roles_out, may be NULL) and as index
 * files (fixed_out / handle_out, may be NULL). */
int cli_write_selection_files(const CliMesh *m,
                              const char *fixed_slab,
                              const char *handle_slab,
                              const char *fixed_out,
                              const char *handle_out,
                              unsigned char *roles_out);
/* role_count[role] over nv vertices. */
void cli_count_roles(const unsigned char *roles, int nv, int r_counts[3]);

/* ---- run.c ---- */
typedef struct CliRunOpts {
  int frames;
  const char *out;
  const char *out_frames;
  int use_float;
  const double *rgb; /* vertex colours for written files, or NULL */
} CliRunOpts;

typedef struct CliRunResult {
  double bind_seconds; /* wall time of el_bind measured here */
  double deform_last;  /* wall time of the last frame's el_deform */
  double deform_median;
  double deform_min;
  ElBindInfo info;
  ElDeformInfo last;
  double max_constraint_err; /* max |position - target| over constrained vertices */
  double max_displacement;   /* max |position - rest| */
} CliRunResult;

/* Binds m with the roles and params, deforms ro->frames frames of the transform, writes
 * the outputs. Returns 0 or an exit code after a message. */
int cli_run_deform(const CliMesh *m,
                   const unsigned char *roles,
                   const double *weights,
                   const ElParams *params,
                   const CliTransform *tr,
                   const CliRunOpts *ro,
                   CliRunResult *res);

/* ---- cmd_*.c ---- */
int cli_cmd_deform(CliArgs *a);
int cli_cmd_demo(CliArgs *a);
int cli_cmd_generate(CliArgs *a);
int cli_cmd_info(CliArgs *a);
int cli_cmd_measure(CliArgs *a);

#endif /* ELASTICA_CLI_CLI_H */
