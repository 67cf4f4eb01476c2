# Table of contents (Jupyter Book 1.x, sphinx-external-toc). Chapters are numbered
# across the numbered parts (html: use_multitoc_numbering in _config.yml), so a
# chapter's number is its file's number; the first page (root) has none.
format: jb-book
root: book/index
parts:
- caption: The paper, section by section
  numbered: true
  chapters:
  - file: book/01_introduction
  - file: book/02_models
  - file: book/03_mass_inertia
  - file: book/04_stiffness
  - file: book/05_hip_width
  - file: book/06_leg_length
  - file: book/07_natural_frequency
  - file: book/08_prediction
  - file: book/09_extended
  - file: book/10_active
- caption: Beyond the paper
  numbered: true
  chapters:
  - file: book/11_open_questions
  - file: book/12_stability_maps
  - file: book/13_design
  - file: book/14_edges
  - file: book/15_disagreements
  - file: book/16_linear_theory
- caption: Reference
  chapters:
  - file: book/getting_started
  - file: book/conventions
  - file: book/claims_list
  - file: book/api
  - file: book/architecture
