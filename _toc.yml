# Table of contents (Jupyter Book 1.x, sphinx-external-toc)
format: jb-book
root: book/01_introduction
chapters:
- file: book/02_models
- file: book/03_mass_inertia
- file: book/04_stiffness
- file: book/05_hip_width
- file: book/06_leg_length
- file: book/07_natural_frequency
- file: book/08_prediction
- file: book/09_open_questions
- file: book/10_extended
- file: book/11_active
- file: book/12_stability_maps
- file: book/13_design
- file: book/14_edges
- file: book/15_disagreements
- file: book/16_linear_theory
- file: book/conventions
- file: book/claims_list
- file: book/api
- file: book/architecture
