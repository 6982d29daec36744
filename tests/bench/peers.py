#!/usr/bin/python3
"""Helper of tests/bench/peers.sh (run it with Debian's /usr/bin/python3: python3-open3d 0.16,
python3-matplotlib).

  peers.py poisson CLOUD.ply DEPTH OUT.ply    Open3D's screened Poisson at DEPTH, timed alone;
                                              the mesh cropped to the cloud's bounding box grown
                                              by 1% of its diagonal on every side
  peers.py normal-error MESH TRUTH            mean angle (degrees) between TRUTH's face normals
                                              and MESH's at the closest points
  peers.py report ROWS.tsv TABLE.md PLOT.png  the markdown table (also on stdout) and the plot
"""
import csv
import sys
import time

import numpy as np

CROP_MARGIN = 0.01  # of the cloud's bounding-box diagonal, on every side
NORMAL_SAMPLES = 200_000


def poisson(cloud_path, depth, out_path):
    import open3d as o3d
    cloud = o3d.io.read_point_cloud(cloud_path)
    if not cloud.has_normals():
        sys.exit(f"peers.py: {cloud_path} has no normals")
    start = time.perf_counter()
    mesh, _densities = o3d.geometry.TriangleMesh.create_from_point_cloud_poisson(cloud, depth=depth)
    seconds = time.perf_counter() - start
    uncropped_faces = len(mesh.triangles)
    mesh = mesh.crop(grown_bounding_box(cloud, CROP_MARGIN))
    o3d.io.write_triangle_mesh(out_path, mesh)
    print(f"poisson seconds {seconds:.3f}")
    print(f"points {len(cloud.points)}")
    print(f"uncropped faces {uncropped_faces}")
    print(f"faces {len(mesh.triangles)}")


def grown_bounding_box(cloud, margin):
    import open3d as o3d
    box = cloud.get_axis_aligned_bounding_box()
    low, high = box.get_min_bound(), box.get_max_bound()
    grow = margin * np.linalg.norm(high - low)
    return o3d.geometry.AxisAlignedBoundingBox(low - grow, high + grow)


def mean_normal_error_degrees(mesh_path, truth_path, samples=NORMAL_SAMPLES):
    """Signed: a flipped normal counts as 180 degrees, so orientations must agree."""
    import open3d as o3d
    o3d.utility.random.seed(1)
    truth = o3d.io.read_triangle_mesh(truth_path)
    truth.compute_triangle_normals()
    probes = truth.sample_points_uniformly(samples, use_triangle_normal=True)
    mesh = o3d.io.read_triangle_mesh(mesh_path)
    triangles, normals = triangles_with_area(mesh)
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, dtype=np.float32)),
                        o3d.core.Tensor(triangles.astype(np.uint32)))
    query = o3d.core.Tensor(np.asarray(probes.points, dtype=np.float32))
    closest = scene.compute_closest_points(query)["primitive_ids"].numpy()
    cosine = np.einsum("ij,ij->i", normals[closest], np.asarray(probes.normals))
    return np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))).mean()


def triangles_with_area(mesh):
    """The mesh's triangles of nonzero area (in float32, as the scene sees them) and their unit
    normals. Zero-area ones have no normal, add nothing to the surface, and make Debian's
    Open3D 0.16 abort in compute_closest_points (an Eigen assertion)."""
    vertices = np.asarray(mesh.vertices, dtype=np.float32).astype(np.float64)
    triangles = np.asarray(mesh.triangles)
    a, b, c = (vertices[triangles[:, i]] for i in range(3))
    cross = np.cross(b - a, c - a)
    length = np.linalg.norm(cross, axis=1)
    keep = length > 0
    if not keep.all():
        print(f"normal-error: {np.count_nonzero(~keep)} zero-area triangles left out",
              file=sys.stderr)
    return triangles[keep], cross[keep] / length[keep, None]


COLUMNS = ["cloud", "method", "setting", "reconstruct s", "mesh s", "peak MB", "Chamfer",
           "Hausdorff", "mean normal deg", "size"]


def read_rows(rows_path):
    with open(rows_path, newline="") as f:
        return list(csv.DictReader(f, delimiter="\t"))


def size_text(row):
    if row["method"] == "poisson":
        return f"{int(row['faces'])} faces"
    return f"{int(row['functions'])} functions, {int(row['qsm_bytes']) / 1000:.0f} KB"


def table_line(row):
    if row["reconstruct_s"] == "failed":
        return "| " + " | ".join([row["cloud"], row["method"], row["setting"], "failed"]
                                 + ["-"] * (len(COLUMNS) - 4)) + " |"
    mesh_s = "-" if row["mesh_s"] == "-" else f"{float(row['mesh_s']):.1f}"
    cells = [row["cloud"], row["method"], row["setting"], f"{float(row['reconstruct_s']):.2f}",
             mesh_s, f"{int(row['peak_kib']) / 1024:.0f}", f"{float(row['chamfer']):.2e}",
             f"{float(row['hausdorff']):.2e}", f"{float(row['normal_deg']):.2f}", size_text(row)]
    return "| " + " | ".join(cells) + " |"


def markdown_table(rows):
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    return "\n".join(lines + [table_line(r) for r in rows]) + "\n"


def plot_accuracy_vs_time(rows, plot_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    clouds = list(dict.fromkeys(r["cloud"] for r in rows))
    colours = dict(zip(clouds, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    markers = {"poisson": "s", "quadrics": "o"}
    fig, ax = plt.subplots(figsize=(8, 6))
    for cloud in clouds:
        for method, marker in markers.items():
            picked = [r for r in rows if r["cloud"] == cloud and r["method"] == method
                      and r["reconstruct_s"] != "failed"]
            if not picked:
                continue
            x = [float(r["reconstruct_s"]) for r in picked]
            y = [float(r["chamfer"]) for r in picked]
            ax.plot(x, y, marker=marker, linestyle=":", color=colours[cloud],
                    label=f"{cloud}, {method}")
            for r, xi, yi in zip(picked, x, y):
                ax.annotate(r["setting"], (xi, yi), textcoords="offset points", xytext=(4, 4),
                            fontsize=7, color=colours[cloud])
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("reconstruction seconds")
    ax.set_ylabel("Chamfer mean (fraction of the truth's bounding-box diagonal)")
    ax.set_title("Accuracy against time: Open3D screened Poisson vs quadrics")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(plot_path, dpi=150)


def report(rows_path, table_path, plot_path):
    rows = read_rows(rows_path)
    table = markdown_table(rows)
    with open(table_path, "w") as f:
        f.write(table)
    sys.stdout.write(table)
    plot_accuracy_vs_time(rows, plot_path)


def main(args):
    if len(args) == 4 and args[0] == "poisson":
        poisson(args[1], int(args[2]), args[3])
    elif len(args) == 3 and args[0] == "normal-error":
        print(f"mean normal deg {mean_normal_error_degrees(args[1], args[2]):.4f}")
    elif len(args) == 4 and args[0] == "report":
        report(args[1], args[2], args[3])
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
