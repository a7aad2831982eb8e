// Entry point the viewer (viewer/viewer.js) looks for: the three.js GLTFLoader plugins of
// MEPACK_mesh_compression and MEPACK_properties (formats/js/MepackGLTFLoaderPlugin.js).
export { registerMepack, MepackMeshCompressionExtension, MepackPropertiesExtension, builtinDictionary } from './MepackGLTFLoaderPlugin.js';
export { registerMepack as default } from './MepackGLTFLoaderPlugin.js';
