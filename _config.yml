# Jupyter Book 1.x configuration (https://jupyterbook.org/en/stable/customize/config.html)
title: "frontal: minimum stride frequency for frontal-plane stability"
author: the frontal team
copyright: "2026"
only_build_toc_files: true
exclude_patterns: [_build, .venv, data, .pytest_cache, "**/.ipynb_checkpoints", README.md, benchmarks, tests, "book/_static", "book/_ext"]

execute:
  # jupyter-cache cannot see changes to frontal/ or data/, so always execute;
  # chapters read the committed caches under data/ and take seconds each.
  execute_notebooks: force
  timeout: 1800
  allow_errors: false
  stderr_output: remove-warn

parse:
  myst_enable_extensions: [dollarmath, amsmath, colon_fence, deflist, substitution]

sphinx:
  extra_extensions:
  - sphinx.ext.autodoc
  - sphinx.ext.napoleon
  - sphinxarg.ext
  - sphinx.ext.autosummary
  # MathJax from the book's own files (package sphinx-mathjax-offline, requirements.txt):
  # it copies MathJax into _build/html/_static/mathjax, so math renders offline
  - sphinx-mathjax-offline
  # the API page's signatures as a caller writes them (book/_ext/frontal_api.py)
  local_extensions:
    frontal_api: book/_ext
  config:
    autosummary_generate: false
    mathjax_path: mathjax/tex-chtml.js
    html_show_copyright: false
    nb_merge_streams: true
    # Markdown that cells display (rerun boxes, generated paragraphs) is MyST, so
    # admonitions and {download} links work there too
    nb_render_markdown_format: myst
    html_css_files: [frontal.css]
    html_static_path: [book/_static]
    add_module_names: false  # API entries show the name, the section says the module
    autodoc_member_order: bysource
    autodoc_typehints: description
    autodoc_default_options:
      members: true
      undoc-members: false
    napoleon_numpy_docstring: true
    napoleon_google_docstring: false
    napoleon_use_ivar: true
    suppress_warnings: [mystnb.unknown_mime_type]

html:
  # chapter numbers run on across the numbered parts (else Sphinx restarts at 1 in each)
  use_multitoc_numbering: true
  use_issues_button: false
  use_repository_button: false
