/* SPDX-License-Identifier: GPL-2.0-or-later */

/** \file
 * \ingroup modifiers
 *
 * The checks of the bind data a .blend file holds (see MOD_discrete_elastica_bind_data.h).
 * Plain C without Blender headers, so that `tests/fuzz/` builds it alone. The engine's header
 * is only read for its basis count (#el_basis_count, inline): this file needs the engine
 * neither when the modifier is built with it nor when it is built without it.
 */

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "MOD_discrete_elastica_bind_data.h"

#include "elastica.h"

static bool floats_finite(const float *values, const size_t num)
{
  for (size_t i = 0; i < num; i++) {
    if (!isfinite(values[i])) {
      return false;
    }
  }
  return true;
}

static void floats_endian_switch(float *values, const size_t num)
{
  for (size_t i = 0; i < num; i++) {
    uint32_t word;
    memcpy(&word, &values[i], sizeof(word));
    word = ((word >> 24) & 0xffu) | ((word >> 8) & 0xff00u) | ((word << 8) & 0xff0000u) |
           (word << 24);
    memcpy(&values[i], &word, sizeof(word));
  }
}

static void matrix_unit(float *mat)
{
  for (int i = 0; i < 16; i++) {
    mat[i] = (i % 5 == 0) ? 1.0f : 0.0f;
  }
}

/** Keeps the first damage met. */
static void damage_note(eDiscreteElasticaBindDamage *damage, const eDiscreteElasticaBindDamage d)
{
  if (*damage == DELASTICA_BIND_DATA_OK) {
    *damage = d;
  }
}

static void handles_validate(DiscreteElasticaBindData *data, eDiscreteElasticaBindDamage *damage)
{
  const DiscreteElasticaHandleLayout *layout = &data->handle_layout;
  size_t held = 0;
  if (data->handles != NULL && layout->size > 0) {
    held = data->handles_len / layout->size;
    if (data->handles_len % layout->size != 0 || held > EL_MAX_HANDLES) {
      damage_note(damage, DELASTICA_DAMAGE_HANDLES_LENGTH);
      held = held > EL_MAX_HANDLES ? EL_MAX_HANDLES : held;
    }
  }
  if (*data->handles_num < 0 || (size_t)*data->handles_num != held) {
    damage_note(damage, DELASTICA_DAMAGE_HANDLES_LENGTH);
    *data->handles_num = (int)held;
  }
  for (size_t i = 0; i < held; i++) {
    char *handle = (char *)data->handles + i * layout->size;
    char *name = handle + layout->name_offset;
    if (memchr(name, '\0', layout->name_len) == NULL) {
      name[layout->name_len - 1] = '\0';
      damage_note(damage, DELASTICA_DAMAGE_HANDLE_NAME);
    }
    int flag;
    memcpy(&flag, handle + layout->flag_offset, sizeof(flag));
    float mat[16];
    memcpy(mat, handle + layout->matrix_offset, sizeof(mat));
    if (!floats_finite(mat, 16)) {
      matrix_unit(mat);
      memcpy(handle + layout->matrix_offset, mat, sizeof(mat));
      flag &= ~layout->flag_matrix_valid;
      damage_note(damage, DELASTICA_DAMAGE_HANDLE_MATRIX);
    }
    flag &= layout->flag_mask;
    memcpy(handle + layout->flag_offset, &flag, sizeof(flag));
  }
  const int handles_num = *data->handles_num;
  if (*data->active_handle_index < 0 ||
      *data->active_handle_index >= (handles_num > 1 ? handles_num : 1)) {
    *data->active_handle_index = 0;
  }
}

static void settings_validate(DiscreteElasticaBindData *data, eDiscreteElasticaBindDamage *damage)
{
  for (int i = 0; i < data->enums_num; i++) {
    const DiscreteElasticaEnumSetting *s = &data->enums[i];
    bool known = false;
    for (int k = 0; k < s->items_num; k++) {
      known |= (s->items[k] == (int)*s->value);
    }
    if (!known) {
      *s->value = s->value_default;
      damage_note(damage, DELASTICA_DAMAGE_SETTING);
    }
  }
  for (int i = 0; i < data->floats_num; i++) {
    const DiscreteElasticaFloatSetting *s = &data->floats[i];
    const float value = *s->value;
    if (!(value >= s->min && value <= s->max)) { /* NaN fails both. */
      *s->value = isnan(value) ? s->min : (value < s->min ? s->min : s->max);
      damage_note(damage, DELASTICA_DAMAGE_SETTING);
    }
  }
  for (int i = 0; i < data->ints_num; i++) {
    const DiscreteElasticaIntSetting *s = &data->ints[i];
    if (*s->value < s->min || *s->value > s->max) {
      *s->value = *s->value < s->min ? s->min : s->max;
      damage_note(damage, DELASTICA_DAMAGE_SETTING);
    }
  }
}

/** The rest coordinates: their count against the triangles and the block, then the values. */
static eDiscreteElasticaBindDamage coords_validate(DiscreteElasticaBindData *data)
{
  const bool has_coords = data->verts_num != 0 || data->coords != NULL;
  if (data->verts_num < 0 || data->tris_num < 0 ||
      (data->coords != NULL) != (data->tris_num > 0) || (has_coords && data->verts_num < 3)) {
    return DELASTICA_DAMAGE_COUNTS;
  }
  if (!has_coords) {
    return DELASTICA_BIND_DATA_OK;
  }
  const size_t count = (size_t)data->verts_num * 3;
  if (data->coords == NULL || data->coords_len != sizeof(float) * count) {
    return DELASTICA_DAMAGE_COORDS_LENGTH;
  }
  if (data->endian_switch) {
    floats_endian_switch(data->coords, count);
  }
  return floats_finite(data->coords, count) ? DELASTICA_BIND_DATA_OK :
                                              DELASTICA_DAMAGE_COORDS_VALUE;
}

/** The basis: its count against the rest shape and the handles, the block, then the values
 * past the header (whose words are stored bit for bit and checked by the engine). */
static eDiscreteElasticaBindDamage basis_validate(DiscreteElasticaBindData *data)
{
  if (data->basis_num < 0 || (data->basis != NULL) != (data->basis_num > 0)) {
    return DELASTICA_DAMAGE_BASIS_COUNT;
  }
  if (data->basis == NULL) {
    return DELASTICA_BIND_DATA_OK;
  }
  if (data->coords == NULL ||
      (long long)data->basis_num != el_basis_count(data->verts_num, *data->handles_num)) {
    return DELASTICA_DAMAGE_BASIS_COUNT;
  }
  const size_t count = (size_t)data->basis_num;
  if (data->basis_len != sizeof(float) * count) {
    return DELASTICA_DAMAGE_BASIS_LENGTH;
  }
  if (data->endian_switch) {
    floats_endian_switch(data->basis, count);
  }
  return floats_finite(data->basis + EL_BASIS_HEADER, count - EL_BASIS_HEADER) ?
             DELASTICA_BIND_DATA_OK :
             DELASTICA_DAMAGE_BASIS_VALUE;
}

eDiscreteElasticaBindDamage MOD_discrete_elastica_bind_data_validate(
    DiscreteElasticaBindData *data)
{
  eDiscreteElasticaBindDamage damage = DELASTICA_BIND_DATA_OK;
  handles_validate(data, &damage);
  settings_validate(data, &damage);
  if (data->legacy_matrix != NULL && !floats_finite(data->legacy_matrix, 16)) {
    matrix_unit(data->legacy_matrix);
    *data->flag &= (short)~data->flag_legacy_matrix_valid;
    damage_note(&damage, DELASTICA_DAMAGE_LEGACY_MATRIX);
  }
  const eDiscreteElasticaBindDamage coords = coords_validate(data);
  damage_note(&damage, coords);
  /* The basis is checked against the rest shape: only once that is known to be intact. */
  if (coords == DELASTICA_BIND_DATA_OK) {
    damage_note(&damage, basis_validate(data));
  }
  return damage;
}

const char *MOD_discrete_elastica_bind_damage_str(const eDiscreteElasticaBindDamage damage)
{
  switch (damage) {
    case DELASTICA_BIND_DATA_OK:
      return "the bind data is intact";
    case DELASTICA_DAMAGE_HANDLES_LENGTH:
      return "the handle list's block does not hold its count of handles";
    case DELASTICA_DAMAGE_HANDLE_NAME:
      return "a handle's vertex group name does not end within its field";
    case DELASTICA_DAMAGE_HANDLE_MATRIX:
      return "a handle's stored matrix is not finite";
    case DELASTICA_DAMAGE_SETTING:
      return "a setting is outside its range";
    case DELASTICA_DAMAGE_LEGACY_MATRIX:
      return "the stored Handle Object matrix is not finite";
    case DELASTICA_DAMAGE_COUNTS:
      return "the vertex and triangle counts of the bind disagree";
    case DELASTICA_DAMAGE_COORDS_LENGTH:
      return "the rest coordinates' block does not hold its count of vertices";
    case DELASTICA_DAMAGE_COORDS_VALUE:
      return "a rest coordinate is not finite";
    case DELASTICA_DAMAGE_BASIS_LENGTH:
      return "the basis block does not hold its count of floats";
    case DELASTICA_DAMAGE_BASIS_COUNT:
      return "the basis count disagrees with the vertex and handle counts";
    case DELASTICA_DAMAGE_BASIS_VALUE:
      return "a basis value is not finite";
  }
  return "unknown damage";
}
