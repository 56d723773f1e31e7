"""Random numbers and sampling warps shared by both renderers (a leaf: it imports nothing of photometria).

* ``rng``: counter-based random numbers, pure functions of (seed, pixel, sample, bounce, dimension),
  and each pixel's Owen-scrambled Sobol points.
* ``warps``: the unit square onto the disk, the hemisphere and cosine-power lobes, each with its pdf;
  local frames about a normal; the power heuristic of multiple importance sampling.
* ``pixel``: where inside a pixel the raster renderer samples.

The BRDFs' own importance sampling (which lobe, which warp) belongs to each reflection model
(``photometria.shading.models``), built from these warps.
"""
