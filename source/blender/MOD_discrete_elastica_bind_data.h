/* SPDX-License-Identifier: GPL-2.0-or-later */

/** \file
 * \ingroup modifiers
 *
 * The checks of the Discrete Elastica bind data a .blend file holds, as a pure function: no
 * Blender header, no allocation, nothing read outside the blocks it is given. `blendRead`
 * gathers the counts, the real block lengths (#MEM_allocN_len, before any byte swap) and the
 * setting ranges (from RNA) and calls it; `tests/fuzz/` calls it on inputs made from fuzz bytes.
 */

#pragma once

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Why bind data was found damaged (the first reason met; 0: intact). */
typedef enum eDiscreteElasticaBindDamage {
  DELASTICA_BIND_DATA_OK = 0,
  /** The handle block does not hold exactly `handles_num` handles (or more than the engine's
   * #EL_MAX_HANDLES). */
  DELASTICA_DAMAGE_HANDLES_LENGTH,
  /** A handle's vertex group name does not end within its field. */
  DELASTICA_DAMAGE_HANDLE_NAME,
  /** A handle's stored matrix holds a value that is not finite. */
  DELASTICA_DAMAGE_HANDLE_MATRIX,
  /** A setting is outside its RNA range (or an enum is none of its items). */
  DELASTICA_DAMAGE_SETTING,
  /** The matrix of a file from before the handle list is not finite. */
  DELASTICA_DAMAGE_LEGACY_MATRIX,
  /** The vertex and triangle counts disagree with each other or with the rest block. */
  DELASTICA_DAMAGE_COUNTS,
  /** The rest coordinate block's length is not 3 floats per vertex. */
  DELASTICA_DAMAGE_COORDS_LENGTH,
  /** A rest coordinate is not finite. */
  DELASTICA_DAMAGE_COORDS_VALUE,
  /** The basis block's length is not its count of floats. */
  DELASTICA_DAMAGE_BASIS_LENGTH,
  /** The basis count disagrees with the vertex and handle counts (or there is no rest
   * shape). */
  DELASTICA_DAMAGE_BASIS_COUNT,
  /** A basis value (past its header) is not finite. */
  DELASTICA_DAMAGE_BASIS_VALUE,
} eDiscreteElasticaBindDamage;

/** Where a handle's fields are in the handle block's structs (offsetof of the DNA struct). */
typedef struct DiscreteElasticaHandleLayout {
  size_t size;
  size_t name_offset;
  size_t name_len;
  /** 16 floats. */
  size_t matrix_offset;
  /** An int. */
  size_t flag_offset;
  /** The flags a file may set (the others are cleared). */
  int flag_mask;
  /** The flag that says the matrix is valid (cleared with a matrix reset to identity). */
  int flag_matrix_valid;
} DiscreteElasticaHandleLayout;

typedef struct DiscreteElasticaFloatSetting {
  float *value;
  float min, max;
} DiscreteElasticaFloatSetting;

typedef struct DiscreteElasticaIntSetting {
  int *value;
  int min, max;
} DiscreteElasticaIntSetting;

typedef struct DiscreteElasticaEnumSetting {
  char *value;
  /** The values of its RNA items. */
  const int *items;
  int items_num;
  char value_default;
} DiscreteElasticaEnumSetting;

/**
 * The bind data of one modifier as read from a file: the blocks (NULL when the file has none;
 * the length of a NULL block is not read) with their real lengths in bytes, and the counts the
 * file stores for them. Everything is checked against everything else; nothing is trusted.
 */
typedef struct DiscreteElasticaBindData {
  /** The handle block, `handles_len` bytes. */
  void *handles;
  size_t handles_len;
  DiscreteElasticaHandleLayout handle_layout;
  int *handles_num;
  int *active_handle_index;

  /** 16 floats: the matrix of a file from before the handle list (NULL: none), and the
   * modifier's flags with the one that says it is valid (cleared when it is reset). */
  float *legacy_matrix;
  short *flag;
  short flag_legacy_matrix_valid;

  /** Rest coordinates, `coords_len` bytes; `verts_num * 3` floats when intact. */
  float *coords;
  size_t coords_len;
  int verts_num;
  int tris_num;

  /** The fast-path basis, `basis_len` bytes; `basis_num` floats when intact. */
  float *basis;
  size_t basis_len;
  int basis_num;

  /** The file is of the other endianness: the float blocks are swapped once their lengths
   * are known to be right (the handle block has been converted by Blender's reader). */
  bool endian_switch;

  DiscreteElasticaFloatSetting *floats;
  int floats_num;
  DiscreteElasticaIntSetting *ints;
  int ints_num;
  DiscreteElasticaEnumSetting *enums;
  int enums_num;
} DiscreteElasticaBindData;

/**
 * Checks the bind data and repairs what the modifier keeps when its bind is dropped: the
 * handle count becomes what the block really holds, names are cut inside their field, a
 * non-finite matrix becomes the identity (its valid flag cleared), unknown handle flags are
 * cleared, the active index is put in the list and every setting is clamped to its range
 * (an unknown enum value gets its default, a NaN the range's minimum). The rest coordinates
 * and the basis are not repaired: damaged, the caller drops the bind.
 *
 * What it accepts (#DELASTICA_BIND_DATA_OK) satisfies what the evaluation relies on:
 * - the handle block holds exactly `*handles_num` (at most #EL_MAX_HANDLES) handles, each with
 *   a terminated name, a finite matrix and only known flags; the active index is in the list;
 * - every setting is within its range;
 * - either there is no rest shape (`coords` NULL, `verts_num` and `tris_num` 0, no basis), or
 *   `coords` holds exactly `verts_num >= 3` finite vertices and `tris_num > 0`;
 * - the basis, if any, belongs to a rest shape, holds exactly `basis_num` floats and that is
 *   the engine's count for `verts_num` and the handles (#el_basis_count), its values past the
 *   header finite.
 * The lengths are compared before any byte is read or swapped.
 */
eDiscreteElasticaBindDamage MOD_discrete_elastica_bind_data_validate(
    DiscreteElasticaBindData *data);

/** A sentence for the damage, for the file's read report. */
const char *MOD_discrete_elastica_bind_damage_str(eDiscreteElasticaBindDamage damage);

#ifdef __cplusplus
}
#endif
