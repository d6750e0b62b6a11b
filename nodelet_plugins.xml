<library path="lib/libir_terrain_nodelet">
  <class name="ir_terrain/TerrainNodelet" type="ir_terrain::ros_io::TerrainNodelet"
         base_class_type="nodelet::Nodelet">
    <description>
      Terrain segmentation of an IR camera: publishes labels, labels_color and confidence.
    </description>
  </class>
</library>
