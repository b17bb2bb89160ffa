/*
 * select.c - index files, coordinate slabs, weights (see select.h).
 */
#include "select.h"

#include "clierr.h"
#include "textfile.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int cli_slab_parse(const char *expr, CliSlab *r_slab, char *err, size_t errlen)
{
  memset(r_slab, 0, sizeof(*r_slab));
  const char *s = expr;
  for (;;) {
    while (isspace((unsigned char)*s))
      s++;
    if (r_slab->num_conds == CLI_SLAB_MAX_CONDS)
      return cli_err(err, errlen, "slab '%s': at most %d conditions", expr, CLI_SLAB_MAX_CONDS);
    int axis;
    switch (tolower((unsigned char)*s)) {
      case 'x':
        axis = 0;
        break;
      case 'y':
        axis = 1;
        break;
      case 'z':
        axis = 2;
        break;
      default:
        return cli_err(err,
                       errlen,
                       "slab '%s': expected an axis x, y or z at \"%s\" (form: 'x<-0.45', "
                       "'z>=2.0', 'x>0&x<1')",
                       expr,
                       s);
    }
    s++;
    while (isspace((unsigned char)*s))
      s++;
    int op;
    if (s[0] == '<' && s[1] == '=')
      op = 1, s += 2;
    else if (s[0] == '>' && s[1] == '=')
      op = 3, s += 2;
    else if (s[0] == '<')
      op = 0, s += 1;
    else if (s[0] == '>')
      op = 2, s += 1;
    else
      return cli_err(err, errlen, "slab '%s': expected one of < <= > >= after the axis", expr);
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || !isfinite(v))
      return cli_err(err, errlen, "slab '%s': expected a finite number after the operator", expr);
    int k = r_slab->num_conds++;
    r_slab->axis[k] = axis;
    r_slab->op[k] = op;
    r_slab->value[k] = v;
    s = end;
    while (isspace((unsigned char)*s))
      s++;
    if (!*s)
      break;
    if (*s == '&' || *s == ',') {
      s++;
      if (*s == '&')
        s++; /* accept "&&" */
      continue;
    }
    return cli_err(err, errlen, "slab '%s': unexpected \"%s\"", expr, s);
  }
  return 0;
}

int cli_slab_match(const CliSlab *slab, const double p[3])
{
  for (int k = 0; k < slab->num_conds; k++) {
    double c = p[slab->axis[k]], v = slab->value[k];
    int ok;
    switch (slab->op[k]) {
      case 0:
        ok = c < v;
        break;
      case 1:
        ok = c <= v;
        break;
      case 2:
        ok = c > v;
        break;
      default:
        ok = c >= v;
        break;
    }
    if (!ok)
      return 0;
  }
  return 1;
}

int cli_select_slab(const double *co,
                    int num_verts,
                    const char *expr,
                    unsigned char *mark,
                    char *err,
                    size_t errlen)
{
  CliSlab slab;
  if (cli_slab_parse(expr, &slab, err, errlen))
    return -1;
  int count = 0;
  for (int i = 0; i < num_verts; i++)
    if (cli_slab_match(&slab, co + 3 * (size_t)i)) {
      mark[i] = 1;
      count++;
    }
  return count;
}

/* Reads a text file; calls fn(token, lineno, ctx) for every whitespace-separated word
 * outside '#' comments. The file must be text (a NUL byte is an error, not the end of a
 * word). */
typedef int (*TokenFn)(const char *tok, int lineno, void *ctx);

static int for_each_token_text(
    const char *name, char *text, size_t len, TokenFn fn, void *ctx, char *err, size_t errlen)
{
  int rc = cli_check_text(name, text, 0, len, err, errlen);
  int lineno = 1;
  char *p = text;
  while (!rc && p < text + len) {
    if (*p == '#') {
      while (p < text + len && *p != '\n')
        p++;
      continue;
    }
    if (isspace((unsigned char)*p)) {
      lineno += *p == '\n';
      p++;
      continue;
    }
    char *tok = p;
    while (p < text + len && !isspace((unsigned char)*p) && *p != '#')
      p++;
    char save = *p;
    *p = '\0';
    rc = fn(tok, lineno, ctx);
    *p = save;
  }
  return rc;
}

/* Reads path and calls parse on its text. */
typedef int (*TextParser)(
    const char *name, char *text, size_t len, int num_verts, void *out, char *err, size_t errlen);

static int parse_file(
    const char *path, TextParser parse, int num_verts, void *out, char *err, size_t errlen)
{
  char *text;
  size_t len;
  int rc = cli_read_text_file(path, &text, &len, err, errlen);
  if (rc)
    return rc;
  rc = parse(path, text, len, num_verts, out, err, errlen);
  free(text);
  return rc;
}

/* A 0-based vertex index word of path:lineno, in [0, num_verts). */
static int vertex_index(const char *path,
                        int lineno,
                        const char *tok,
                        int num_verts,
                        const char *expected,
                        long *r,
                        char *err,
                        size_t errlen)
{
  char *end;
  errno = 0;
  long v = strtol(tok, &end, 10);
  if (end == tok || *end || errno)
    return cli_err(
        err, errlen, "%s:%d: \"%s\" is not a vertex index (%s)", path, lineno, tok, expected);
  if (v < 0 || v >= num_verts)
    return cli_err(err,
                   errlen,
                   "%s:%d: vertex index %ld out of range (mesh has %d vertices: 0..%d)",
                   path,
                   lineno,
                   v,
                   num_verts,
                   num_verts - 1);
  *r = v;
  return 0;
}

typedef struct IndexCtx {
  const char *path;
  int num_verts;
  unsigned char *mark;
  unsigned char *seen;
  int distinct;
  char *err;
  size_t errlen;
} IndexCtx;

static int index_token(const char *tok, int lineno, void *vctx)
{
  IndexCtx *c = vctx;
  long v = 0;
  int rc = vertex_index(
      c->path, lineno, tok, c->num_verts, "0-based integer", &v, c->err, c->errlen);
  if (rc)
    return rc;
  if (!c->seen[v]) {
    c->seen[v] = 1;
    c->distinct++;
  }
  c->mark[v] = 1;
  return 0;
}

int cli_select_index_text(const char *name,
                          char *text,
                          size_t len,
                          int num_verts,
                          unsigned char *mark,
                          char *err,
                          size_t errlen)
{
  IndexCtx c = {
      name, num_verts, mark, calloc((size_t)(num_verts ? num_verts : 1), 1), 0, err, errlen};
  if (!c.seen)
    return cli_err_memory(err, errlen, "out of memory");
  int rc = for_each_token_text(name, text, len, index_token, &c, err, errlen);
  free(c.seen);
  return rc ? rc : c.distinct;
}

static int index_parser(
    const char *name, char *text, size_t len, int num_verts, void *out, char *err, size_t errlen)
{
  return cli_select_index_text(name, text, len, num_verts, out, err, errlen);
}

int cli_select_index_file(
    const char *path, int num_verts, unsigned char *mark, char *err, size_t errlen)
{
  return parse_file(path, index_parser, num_verts, mark, err, errlen);
}

typedef struct WeightCtx {
  const char *path;
  int num_verts;
  double *weights;
  int have_index;
  long index;
  int index_line;
  char *err;
  size_t errlen;
} WeightCtx;

static int weight_token(const char *tok, int lineno, void *vctx)
{
  WeightCtx *c = vctx;
  if (!c->have_index) {
    int rc = vertex_index(c->path,
                          lineno,
                          tok,
                          c->num_verts,
                          "expected \"INDEX WEIGHT\" pairs",
                          &c->index,
                          c->err,
                          c->errlen);
    if (rc)
      return rc;
    c->index_line = lineno;
    c->have_index = 1;
    return 0;
  }
  char *end;
  double w = strtod(tok, &end);
  if (end == tok || *end || !isfinite(w) || w < 0.0 || w > 1.0)
    return cli_err(c->err,
                   c->errlen,
                   "%s:%d: weight \"%s\" must be a number in [0, 1]",
                   c->path,
                   lineno,
                   tok);
  c->weights[c->index] = w;
  c->have_index = 0;
  return 0;
}

int cli_read_weights_text(const char *name,
                          char *text,
                          size_t len,
                          int num_verts,
                          double *weights,
                          char *err,
                          size_t errlen)
{
  WeightCtx c = {name, num_verts, weights, 0, 0, 0, err, errlen};
  int rc = for_each_token_text(name, text, len, weight_token, &c, err, errlen);
  if (rc)
    return rc;
  if (c.have_index)
    return cli_err(err, errlen, "%s:%d: index %ld has no weight", name, c.index_line, c.index);
  return 0;
}

static int weights_parser(
    const char *name, char *text, size_t len, int num_verts, void *out, char *err, size_t errlen)
{
  return cli_read_weights_text(name, text, len, num_verts, out, err, errlen);
}

int cli_read_weights_file(
    const char *path, int num_verts, double *weights, char *err, size_t errlen)
{
  return parse_file(path, weights_parser, num_verts, weights, err, errlen);
}

int cli_write_index_file(const char *path,
                         const unsigned char *mark,
                         int num_verts,
                         const char *comment,
                         char *err,
                         size_t errlen)
{
  CliAtomicFile af;
  int rc = cli_atomic_open(&af, path, err, errlen);
  if (rc)
    return rc;
  if (comment)
    fprintf(af.f, "# %s\n", comment);
  int n = 0;
  for (int i = 0; i < num_verts; i++)
    if (mark[i])
      n++;
  fprintf(af.f, "# %d vertex indices, 0-based\n", n);
  for (int i = 0; i < num_verts; i++)
    if (mark[i])
      fprintf(af.f, "%d\n", i);
  return cli_atomic_commit(&af, err, errlen);
}

int cli_roles_from_marks(int num_verts,
                         const unsigned char *fixed,
                         const unsigned char *handle,
                         unsigned char *roles,
                         char *err,
                         size_t errlen)
{
  for (int i = 0; i < num_verts; i++) {
    int fx = fixed && fixed[i], hd = handle && handle[i];
    if (fx && hd)
      return cli_err(err,
                     errlen,
                     "vertex %d is selected as both fixed and handle; make the "
                     "selections disjoint",
                     i);
    roles[i] = (unsigned char)(hd ? 2 : fx ? 1 : 0);
  }
  return 0;
}
