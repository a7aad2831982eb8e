// Entry point the viewer (viewer/viewer.js) looks for: the three.js GLTFLoader plugins of
// MEPACK_mesh_compression, MEPACK_properties and MEPACK_nodes (formats/js/MepackGLTFLoaderPlugin.js).
export { registerMepack, MepackMeshCompressionExtension, MepackPropertiesExtension, MepackNodesExtension, builtinDictionary } from './MepackGLTFLoaderPlugin.js';
export { registerMepack as default } from './MepackGLTFLoaderPlugin.js';
