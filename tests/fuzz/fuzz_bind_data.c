/*
 * fuzz_bind_data.c - libFuzzer target for the checks of the Discrete Elastica bind data a
 * .blend holds (MOD_discrete_elastica_bind_data_validate, which blendRead calls with the
 * counts, the real block lengths and the setting ranges of a file). Built by tests/fuzz/run.sh
 * with -fsanitize=fuzzer,address,undefined, as the readers' targets are.
 *
 * The fuzz bytes are read as (little-endian; missing bytes read as 0):
 *   byte 0       mode: bit 0 the file is of the other endianness, bit 1 "intact" (see below),
 *                bit 2 a rest-coordinate block, bit 3 a basis block, bit 4 a handle block,
 *                bit 5 the matrix of a file from before the handle list;
 *   5 x int32    the counts the file stores: handles, vertices, triangles, basis floats, the
 *                active handle;
 *   3 x int16    each block's length less the length its count asks for, in bytes;
 *   7 x float, 2 x int32, 5 bytes: the settings (ranges as RNA's);
 *   16 x float   the matrix of a file from before the handle list (with bit 5);
 *   the rest     the blocks' bytes, repeated to fill them (so NaN, infinities, unterminated
 *                names and stray flags come from the fuzzer).
 * Every block is allocated at exactly its length, so reading past one trips ASan. A block is at
 * most FUZZ_MAX_BLOCK bytes; the counts are passed as they are (huge and negative ones too).
 *
 * Checked on every input (abort on failure): what the function keeps satisfies what the
 * modifier relies on after a dropped bind (a handle count the block holds, terminated names,
 * finite matrices, known flags, an active index in the list, every setting in its range); what
 * it accepts satisfies what the evaluation relies on (each block exactly the length of its
 * count, the counts consistent with each other and with the engine's basis count, every rest
 * coordinate and basis value finite). With the "intact" bit the input is made consistent first
 * (counts, lengths, finite values, stored swapped for the other endianness) and must be
 * accepted, with its values read back as written.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "MOD_discrete_elastica_bind_data.h"
#include "elastica.h"

enum { FUZZ_MAX_BLOCK = 1 << 16, FUZZ_INTACT_MAX_VERTS = 500 };

/* The DNA handle's layout (DNA_modifier_types.h): the checks only know it through offsets. */
typedef struct FuzzHandle {
  char vgroup_name[64];
  void *object;
  int flag;
  char _pad0[4];
  float bind_mat[4][4];
} FuzzHandle;

enum { HANDLE_INVERT = 1, HANDLE_MAT_VALID = 2, LEGACY_MAT_VALID = 8 };

static void require(int cond, const char *what)
{
  if (!cond) {
    fprintf(stderr, "fuzz_bind_data: invariant broken: %s\n", what);
    abort();
  }
}

typedef struct Reader {
  const uint8_t *data;
  size_t size, pos;
} Reader;

static uint32_t read_u32(Reader *r)
{
  uint32_t v = 0;
  for (int k = 0; k < 4; k++, r->pos++)
    v |= (uint32_t)(r->pos < r->size ? r->data[r->pos] : 0) << (8 * k);
  return v;
}

static int16_t read_i16(Reader *r)
{
  uint16_t v = 0;
  for (int k = 0; k < 2; k++, r->pos++)
    v |= (uint16_t)((r->pos < r->size ? r->data[r->pos] : 0) << (8 * k));
  return (int16_t)v;
}

static uint8_t read_u8(Reader *r)
{
  const uint8_t v = r->pos < r->size ? r->data[r->pos] : 0;
  r->pos++;
  return v;
}

static float read_float(Reader *r)
{
  const uint32_t w = read_u32(r);
  float f;
  memcpy(&f, &w, sizeof(f));
  return f;
}

/* A block of exactly `len` bytes filled from the rest of the input (NULL when absent). */
static void *block_new(const Reader *r, int present, size_t len)
{
  if (!present)
    return NULL;
  uint8_t *b = malloc(len > 0 ? len : 1);
  require(b != NULL, "allocation");
  const size_t rest = r->pos < r->size ? r->size - r->pos : 0;
  for (size_t i = 0; i < len; i++)
    b[i] = rest ? r->data[r->pos + i % rest] : (uint8_t)i;
  if (len == 0) {
    /* A zero-length block: ASan sees any read of it. */
    free(b);
    b = malloc(0);
    require(b != NULL, "allocation");
  }
  return b;
}

/* The length a count asks for, plus the fuzzed difference, kept within [0, FUZZ_MAX_BLOCK]. */
static size_t block_len(long long count, size_t item, int delta)
{
  long long want = count >= 0 && count <= FUZZ_MAX_BLOCK ? count * (long long)item : 0;
  long long len = want + delta;
  if (len < 0)
    len = 0;
  return (size_t)(len > FUZZ_MAX_BLOCK ? FUZZ_MAX_BLOCK : len);
}

static void swap_words(float *v, size_t n)
{
  for (size_t i = 0; i < n; i++) {
    uint32_t w;
    memcpy(&w, &v[i], 4);
    w = (w >> 24) | ((w >> 8) & 0xff00u) | ((w << 8) & 0xff0000u) | (w << 24);
    memcpy(&v[i], &w, 4);
  }
}

static int all_finite(const float *v, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!isfinite(v[i]))
      return 0;
  return 1;
}

static void make_finite(float *v, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!isfinite(v[i]))
      v[i] = (float)i;
}

/* The settings' RNA ranges (rna_modifier.c), and the enums' items. */
static const float float_min[7] = {0.0f, 0.0f, 1e-6f, 1e-10f, 1e-6f, 1e-9f, 0.0f};
static const float float_max[7] = {3.4e38f, 3.4e38f, 1e12f, 1.0f, 1e6f, 1.0f, 3.4e38f};
static const int int_min[2] = {1, 1}, int_max[2] = {10000, 1000};
static const int enum_items[5][6] = {
    {0, 1, 2, 3, 4, 5}, {0, 1, 2, 3}, {0, 1}, {0, 1}, {0, 1, 2, 3}};
static const int enum_items_num[5] = {6, 4, 2, 2, 4};

static int in_items(int v, int e)
{
  for (int k = 0; k < enum_items_num[e]; k++)
    if (enum_items[e][k] == v)
      return 1;
  return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *bytes, size_t size)
{
  Reader r = {bytes, size, 0};
  const uint8_t mode = read_u8(&r);
  const int intact = (mode & 2) != 0;
  int handles_num = (int)read_u32(&r);
  int verts_num = (int)read_u32(&r);
  int tris_num = (int)read_u32(&r);
  int basis_num = (int)read_u32(&r);
  int active = (int)read_u32(&r);
  int handles_delta = read_i16(&r), coords_delta = read_i16(&r), basis_delta = read_i16(&r);
  float floats[7];
  int ints[2];
  char enums[5];
  for (int i = 0; i < 7; i++)
    floats[i] = read_float(&r);
  for (int i = 0; i < 2; i++)
    ints[i] = (int)read_u32(&r);
  for (int i = 0; i < 5; i++)
    enums[i] = (char)read_u8(&r);
  float legacy[16];
  for (int i = 0; i < 16; i++)
    legacy[i] = read_float(&r);
  int has_coords = (mode & 4) != 0, has_basis = (mode & 8) != 0, has_handles = (mode & 16) != 0;

  if (intact) {
    /* A consistent input: the counts agree, the blocks have their lengths. */
    handles_num = has_handles ? 1 + (int)((unsigned)handles_num % 4u) : 0;
    verts_num = has_coords ? 3 + (int)((unsigned)verts_num % (FUZZ_INTACT_MAX_VERTS - 2)) : 0;
    tris_num = has_coords ? 1 + (int)((unsigned)tris_num % 1000u) : 0;
    has_basis = has_basis && has_coords;
    basis_num = has_basis ? (int)el_basis_count(verts_num, handles_num) : 0;
    active = handles_num > 0 ? (int)((unsigned)active % (unsigned)handles_num) : 0;
    handles_delta = coords_delta = basis_delta = 0;
    for (int i = 0; i < 7; i++)
      if (!(floats[i] >= float_min[i] && floats[i] <= float_max[i]))
        floats[i] = float_min[i];
    for (int i = 0; i < 2; i++)
      if (ints[i] < int_min[i] || ints[i] > int_max[i])
        ints[i] = int_min[i];
    for (int i = 0; i < 5; i++)
      enums[i] = (char)enum_items[i][(unsigned char)enums[i] % enum_items_num[i]];
  }

  const size_t handles_len = block_len(
      has_handles ? handles_num : 0, sizeof(FuzzHandle), handles_delta);
  const size_t coords_len = block_len(verts_num, 3 * sizeof(float), coords_delta);
  const size_t basis_len = block_len(basis_num, sizeof(float), basis_delta);
  FuzzHandle *handles = block_new(&r, has_handles, handles_len);
  float *coords = block_new(&r, has_coords, coords_len);
  float *basis = block_new(&r, has_basis, basis_len);
  short flag = LEGACY_MAT_VALID;
  if (intact)
    make_finite(legacy, 16);
  const int legacy_finite = all_finite(legacy, 16);

  /* What an intact input holds, to compare after the call. */
  float *coords_want = NULL, *basis_want = NULL;
  if (intact) {
    for (int h = 0; h < handles_num; h++) {
      handles[h].vgroup_name[sizeof(handles[h].vgroup_name) - 1] = '\0';
      make_finite(&handles[h].bind_mat[0][0], 16);
      handles[h].flag &= HANDLE_INVERT | HANDLE_MAT_VALID;
    }
    if (coords) {
      make_finite(coords, coords_len / sizeof(float));
      coords_want = malloc(coords_len);
      memcpy(coords_want, coords, coords_len);
    }
    if (basis) {
      make_finite(basis, basis_len / sizeof(float));
      basis_want = malloc(basis_len);
      memcpy(basis_want, basis, basis_len);
    }
    if (mode & 1) {
      /* The file stores them in the other byte order. */
      if (coords)
        swap_words(coords, coords_len / sizeof(float));
      if (basis)
        swap_words(basis, basis_len / sizeof(float));
    }
  }

  DiscreteElasticaFloatSetting fs[7];
  DiscreteElasticaIntSetting is[2];
  DiscreteElasticaEnumSetting es[5];
  for (int i = 0; i < 7; i++)
    fs[i] = (DiscreteElasticaFloatSetting){&floats[i], float_min[i], float_max[i]};
  for (int i = 0; i < 2; i++)
    is[i] = (DiscreteElasticaIntSetting){&ints[i], int_min[i], int_max[i]};
  for (int i = 0; i < 5; i++)
    es[i] = (DiscreteElasticaEnumSetting){&enums[i], enum_items[i], enum_items_num[i], 0};
  const int handles_num_stored = handles_num;
  DiscreteElasticaBindData d = {
      .handles = handles,
      .handles_len = handles_len,
      .handle_layout = {sizeof(FuzzHandle),
                        offsetof(FuzzHandle, vgroup_name),
                        sizeof(handles->vgroup_name),
                        offsetof(FuzzHandle, bind_mat),
                        offsetof(FuzzHandle, flag),
                        HANDLE_INVERT | HANDLE_MAT_VALID,
                        HANDLE_MAT_VALID},
      .handles_num = &handles_num,
      .active_handle_index = &active,
      .legacy_matrix = (mode & 32) ? legacy : NULL,
      .flag = &flag,
      .flag_legacy_matrix_valid = LEGACY_MAT_VALID,
      .coords = coords,
      .coords_len = coords_len,
      .verts_num = verts_num,
      .tris_num = tris_num,
      .basis = basis,
      .basis_len = basis_len,
      .basis_num = basis_num,
      .endian_switch = (mode & 1) != 0,
      .floats = fs,
      .floats_num = 7,
      .ints = is,
      .ints_num = 2,
      .enums = es,
      .enums_num = 5,
  };
  const eDiscreteElasticaBindDamage damage = MOD_discrete_elastica_bind_data_validate(&d);
  require(MOD_discrete_elastica_bind_damage_str(damage)[0] != '\0', "a damage has a sentence");

  /* What the modifier keeps after the call, damaged or not. */
  const size_t held = handles ? handles_len / sizeof(FuzzHandle) : 0;
  require(handles_num >= 0 && handles_num <= EL_MAX_HANDLES && (size_t)handles_num <= held,
          "the handle count is what the block holds");
  for (int h = 0; h < handles_num; h++) {
    require(memchr(handles[h].vgroup_name, '\0', sizeof(handles[h].vgroup_name)) != NULL,
            "handle names end within their field");
    require(all_finite(&handles[h].bind_mat[0][0], 16), "handle matrices are finite");
    require((handles[h].flag & ~(HANDLE_INVERT | HANDLE_MAT_VALID)) == 0, "known handle flags");
  }
  require(active >= 0 && active < (handles_num > 1 ? handles_num : 1), "active handle in list");
  for (int i = 0; i < 7; i++)
    require(floats[i] >= float_min[i] && floats[i] <= float_max[i], "float setting in range");
  for (int i = 0; i < 2; i++)
    require(ints[i] >= int_min[i] && ints[i] <= int_max[i], "int setting in range");
  for (int i = 0; i < 5; i++)
    require(in_items(enums[i], i), "enum setting one of its items");
  if (mode & 32) {
    require(all_finite(legacy, 16), "the older files' matrix is finite");
    require(legacy_finite == ((flag & LEGACY_MAT_VALID) != 0),
            "a reset older files' matrix is not valid");
  }

  if (damage == DELASTICA_BIND_DATA_OK) {
    /* What the evaluation relies on. */
    require(handles_num == handles_num_stored, "accepted: the stored handle count");
    require(handles == NULL ? handles_num == 0 :
                              handles_len == (size_t)handles_num * sizeof(FuzzHandle),
            "accepted: the handle block holds exactly its count");
    if (coords == NULL) {
      require(verts_num == 0 && tris_num == 0 && basis == NULL, "accepted: no rest, no basis");
    }
    else {
      require(verts_num >= 3 && tris_num > 0, "accepted: a rest shape has faces");
      require(coords_len == sizeof(float) * 3 * (size_t)verts_num,
              "accepted: 3 floats per vertex");
      require(all_finite(coords, 3 * (size_t)verts_num), "accepted: finite rest coordinates");
    }
    require((basis == NULL) == (basis_num == 0), "accepted: basis and its count");
    if (basis != NULL) {
      require(coords != NULL, "accepted: a basis belongs to a rest shape");
      require((long long)basis_num == el_basis_count(verts_num, handles_num),
              "accepted: the engine's basis count");
      require(basis_len == sizeof(float) * (size_t)basis_num, "accepted: the basis length");
      require(all_finite(basis + EL_BASIS_HEADER, (size_t)basis_num - EL_BASIS_HEADER),
              "accepted: finite basis values");
    }
  }
  if (intact) {
    require(damage == DELASTICA_BIND_DATA_OK, "an intact input is accepted");
    require(!coords || memcmp(coords, coords_want, coords_len) == 0, "rest read back as written");
    require(!basis || memcmp(basis, basis_want, basis_len) == 0, "basis read back as written");
  }
  free(coords_want);
  free(basis_want);
  free(handles);
  free(coords);
  free(basis);
  return 0;
}
