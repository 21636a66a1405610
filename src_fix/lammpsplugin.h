/* -*- c++ -*- ----------------------------------------------------------
   granfluct: the LAMMPS plugin ABI.

   The PyPI LAMMPS wheel ships the public headers but not lammpsplugin.h.
   This declaration reproduces the host's registration struct exactly
   (LAMMPS src/PLUGIN/lammpsplugin.h, stable 22 Jul 2025): version, style,
   name, info, author, a union of creator function pointers, handle.
   A fix registers through creator.v2.  If a future LAMMPS changes the
   layout, build against that version's own lammpsplugin.h instead
   (see DEVELOPERS.md).
------------------------------------------------------------------------- */

#ifndef GRANFLUCT_LAMMPSPLUGIN_H
#define GRANFLUCT_LAMMPSPLUGIN_H

extern "C" {
typedef void *(lammpsplugin_factory1) (void *);
typedef void *(lammpsplugin_factory2) (void *, int, char **);

typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
    lammpsplugin_factory1 *v3;
  } creator;
  void *handle;
} lammpsplugin_t;

typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
typedef void (*lammpsplugin_initfunc)(void *, void *, void *);

void lammpsplugin_init(void *lmp, void *handle, void *regfunc);
}

#endif
