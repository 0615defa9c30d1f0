"""The sections of ``orthoglide report``, one module each.

The interface
-------------
A section is a function ``section(context, settings) -> Section | None`` in its own module
of this package:

* ``context`` (:class:`~orthoglide_pin.report.section.ReportContext`) carries what the
  sections share: the geometry, the gauge noise ``sigma_mm``, the ``folder`` being written
  and where the geometry came from. Use what it holds rather than rebuilding it.
* ``settings`` (:class:`~orthoglide_pin.report.settings.ReportSettings`) says how much work
  to do; a section that needs a setting of its own adds a field with a default there (and,
  if it is slow, a small value in ``QUICK``).
* It returns a :class:`~orthoglide_pin.report.section.Section`: the title (the report
  numbers it), the Markdown body (build it with :mod:`orthoglide_pin.report.markdown`:
  ``join``, ``table``, ``image``, ``code``), its entries of ``report.json`` (top-level
  keys, unique across sections, units in the names) and the file names of the figures it
  wrote into ``context.folder`` (with :mod:`orthoglide_pin.report.plots`). It returns
  ``None`` when the settings leave it out (the viewer page without ``settings.viewer``).
* The report times each section and writes the times into ``report.json``
  (``"sections"``: name, title, seconds, figures); the section does not time itself.

Adding a section
----------------
A new module here with its ``section`` function, plus one line in
:data:`orthoglide_pin.report.report.SECTIONS` (the order of the report). Test it on its
own on a small case in ``tests/test_report_sections.py``: call ``section(context,
QUICK)`` with a ``tmp_path`` folder and check its numbers against an independent
computation.
"""
