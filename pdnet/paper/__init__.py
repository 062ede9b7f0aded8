"""The paper's application, on top of the library: its data, the Table 2 runs, the pipeline, the report.

- :mod:`pdnet.paper.data`: Tables 1 and 2, geometry, loading, density (one module);
- :mod:`pdnet.paper.table`: the four network cases of Table 2 (``pdnet paper-table``);
- :mod:`pdnet.paper.pipeline`: the staged chain MD fibre -> PD constants -> networks (``pdnet paper``);
- :mod:`pdnet.paper.report`: ``summary.md``, ``summary.html``, ``results.json`` and the figures.
"""
